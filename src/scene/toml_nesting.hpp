#pragma once
// How deeply a TOML text nests, measured before toml++ parses it: toml++ descends once per level
// of table headers, dotted keys, arrays and inline tables, and a file a few hundred kilobytes
// long can nest deeply enough to overflow the stack (a header [a.a.a...] 50000 levels deep, a
// dotted key 100000 deep). A scene nests at most a few levels, so the reader refuses anything
// beyond kMaxTomlNesting with an error instead.
#include <cstddef>
#include <string_view>

namespace gpf {

inline constexpr int kMaxTomlNesting = 100;

struct TomlNesting {
  int depth = 0;  // the deepest level seen (stops counting once it exceeds the limit)
  int line = 0;   // where that was, from 1
};

// The nesting of text: the components of a table header, plus those of a dotted key, plus one
// per enclosing array or inline table, at the deepest place. Strings and comments do not count.
// Stops at the first place deeper than limit. Text that is not valid TOML gets a depth that is
// never less than what toml++ would descend before it reports the error.
TomlNesting toml_nesting(std::string_view text, int limit = kMaxTomlNesting);

}  // namespace gpf
