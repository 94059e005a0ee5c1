#pragma once
// The one form of every error gpf prints: "gpf: error: <what>" on stderr, a single line for
// every command (gpf sweep reads the same prefix back from a point's log).
#include <fmt/format.h>

#include <cstdio>
#include <string_view>

namespace gpf {

inline constexpr std::string_view kErrorPrefix = "gpf: error: ";

inline void print_error(std::string_view message) {
  fmt::print(stderr, "{}{}\n", kErrorPrefix, message);
}

}  // namespace gpf
