#pragma once
// Numbers from text without exceptions (std::from_chars): the whole text, surrounding blanks aside,
// must be the number; anything else is nothing. (std::stod would take "3abc" as 3 and throws on
// "abc", which callers caught as control flow.)
#include <charconv>
#include <optional>
#include <string_view>

namespace interfero {

namespace detail {
inline std::string_view trim_blanks(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string_view::npos) return {};
  return s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1);
}
template <class T>
std::optional<T> parse_whole(std::string_view text) {
  text = trim_blanks(text);
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);  // (from_chars takes no '+')
  T v{};
  const char* end = text.data() + text.size();
  const auto [p, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || ec != std::errc() || p != end) return std::nullopt;
  return v;
}
}  // namespace detail

inline std::optional<double> parse_double(std::string_view text) { return detail::parse_whole<double>(text); }
inline std::optional<long long> parse_integer(std::string_view text) { return detail::parse_whole<long long>(text); }

}  // namespace interfero
