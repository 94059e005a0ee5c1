#pragma once
// The one form of every error gpf prints: "gpf: error: <what>" on stderr, a single line for
// every command (gpf sweep reads the same prefix back from a point's log). Nothing else spells
// the prefix: print with print_error, read back with error_message.
#include <fmt/format.h>

#include <cstdio>
#include <string>
#include <string_view>

namespace gpf {

inline constexpr std::string_view kErrorPrefix = "gpf: error: ";

inline void print_error(std::string_view message) {
  fmt::print(stderr, "{}{}\n", kErrorPrefix, message);
}

// The message of a line print_error wrote; any other line as it is.
inline std::string error_message(std::string_view line) {
  if (line.starts_with(kErrorPrefix)) line.remove_prefix(kErrorPrefix.size());
  return std::string(line);
}

}  // namespace gpf
