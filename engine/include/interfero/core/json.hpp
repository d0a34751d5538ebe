#pragma once
// JSON text to a value. nlohmann's parser reports a syntax error by throwing; this is the one place
// that catches it and turns it into a value ("not valid JSON: <where and why>").
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include <interfero/core/error.hpp>

namespace interfero {

template <class Json = nlohmann::json>
Result<Json> parse_json(std::string_view text) {
  try {
    return Json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    return input_error(std::string("not valid JSON: ") + e.what());
  }
}

}  // namespace interfero
