#pragma once
// Parsing of integers from the command line: the whole text must be a
// decimal integer within [min, max]; anything else (signs other than a
// leading '-', spaces, trailing characters, overflow) is a ConfigError
// naming `what` (the option) and the text. sscanf("%d") and strtol wrap or
// saturate silently (issue 30: --shard 4294967296/4294967297 was read as 0/1).
#include <charconv>
#include <concepts>
#include <string>
#include <string_view>
#include <system_error>

#include "granheat/core/error.hpp"

namespace granheat {

// `context` is appended to the message (e.g. the expected form of the whole option).
template <std::integral T>
T parse_integer(std::string_view text, T min, T max, const std::string& what, const std::string& context = "") {
  T value{};
  const std::string digits(text);  // (a copy: cppcheck cannot follow a view's lifetime through a caller's try)
  const char* first = digits.data();
  const char* last = digits.data() + digits.size();
  const auto [ptr, ec] = std::from_chars(first, last, value);
  if (ec == std::errc::result_out_of_range || (ec == std::errc{} && ptr == last && (value < min || value > max)))
    throw ConfigError(what, "'" + std::string(text) + "' is out of range: must be between " + std::to_string(min) +
                                " and " + std::to_string(max) + context);
  if (ec != std::errc{} || ptr != last || text.empty())
    throw ConfigError(what, "expected an integer, got '" + std::string(text) + "'" + context);
  return value;
}

}  // namespace granheat
