#pragma once
// JSON text to a value. nlohmann's parser reports bad text by throwing; this is the one place that
// catches it and turns it into a value ("not valid JSON: <where and why>"). Not only parse_error:
// a number beyond double's range (1e786260000) is out_of_range (406), thrown by the same parse, so
// the catch is the library's base class.
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include <interfero/core/error.hpp>

namespace interfero {

template <class Json = nlohmann::json>
Result<Json> parse_json(std::string_view text) {
  try {
    return Json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    return input_error(std::string("not valid JSON: ") + e.what());
  }
}

}  // namespace interfero
