#include "scene/toml_nesting.hpp"

#include <algorithm>
#include <vector>

namespace gpf {
namespace {

class Scanner {
 public:
  Scanner(std::string_view text, int limit) : s_(text), limit_(limit) {}

  TomlNesting run() {
    while (!done() && !deep()) statement();
    return result_;
  }

 private:
  bool done() const { return i_ >= s_.size(); }
  bool deep() const { return result_.depth > limit_; }
  char peek(std::size_t ahead = 0) const { return i_ + ahead < s_.size() ? s_[i_ + ahead] : '\0'; }
  void note(int depth) {
    if (depth > result_.depth) result_ = {depth, line_};
  }
  void newline() { ++line_; }

  void skip_comment() {
    while (!done() && peek() != '\n') ++i_;
  }

  // A string starting at i_ (a quote); multi-line ones may hold newlines.
  void skip_string() {
    const char q = peek();
    const bool basic = q == '"';
    if (peek(1) == q && peek(2) == q) {  // """ or '''
      i_ += 3;
      while (!done()) {
        const char c = peek();
        if (basic && c == '\\') {
          if (peek(1) == '\n') newline();
          i_ += 2;
          continue;
        }
        if (c == '\n') newline();
        if (c == q && peek(1) == q && peek(2) == q) {
          i_ += 3;
          while (peek() == q) ++i_;  // up to two quotes of the content right before the end
          return;
        }
        ++i_;
      }
      return;
    }
    ++i_;
    while (!done()) {
      const char c = peek();
      if (c == '\n') return;  // unterminated: toml++ stops here
      if (basic && c == '\\') {
        i_ += 2;
        continue;
      }
      ++i_;
      if (c == q) return;
    }
  }

  // A key (bare, quoted, dotted) up to stop, '\n' or the end: its number of components.
  int key(char stop) {
    int components = 1;
    while (!done()) {
      const char c = peek();
      if (c == stop || c == '\n') break;
      if (c == '"' || c == '\'') {
        skip_string();
        continue;
      }
      if (c == '.') ++components;
      if (c == '#') break;
      ++i_;
    }
    return components;
  }

  void statement() {
    // Blank lines and comments between statements.
    for (;;) {
      const char c = peek();
      if (done()) return;
      if (c == '\n') {
        newline();
        ++i_;
      } else if (c == ' ' || c == '\t' || c == '\r') {
        ++i_;
      } else if (c == '#') {
        skip_comment();
      } else {
        break;
      }
    }
    if (peek() == '[') {  // [table] or [[array of tables]]
      ++i_;
      const bool array = peek() == '[';
      if (array) ++i_;
      header_ = key(']') + (array ? 1 : 0);
      note(header_);
      skip_rest_of_line();
      return;
    }
    const int components = key('=');
    note(header_ + components);
    if (peek() != '=') {  // not a key = value line: toml++ fails here
      skip_rest_of_line();
      return;
    }
    ++i_;
    value(header_ + components);
  }

  void skip_rest_of_line() {
    while (!done() && peek() != '\n') {
      if (peek() == '"' || peek() == '\'') {
        skip_string();
        continue;
      }
      ++i_;
    }
  }

  // The value of a key at depth `base`, with every array and inline table in it, to the end of
  // its line (an array may span lines).
  void value(int base) {
    struct Open {
      char bracket;
      int depth;        // the level of the bracket itself
      int value_depth;  // of values in it: its depth, or an inline table's key's
    };
    std::vector<Open> open;
    const auto here = [&] { return open.empty() ? base : open.back().value_depth; };
    while (!done() && !deep()) {
      const char c = peek();
      if (c == '\n') {
        newline();
        ++i_;
        if (open.empty()) return;
        continue;
      }
      if (c == '"' || c == '\'') {
        skip_string();
        continue;
      }
      if (c == '#') {
        skip_comment();
        continue;
      }
      if (c == '[' || c == '{') {
        const int d = here() + 1;
        note(d);
        open.push_back({c, d, d});
        ++i_;
        if (c == '{') inline_key(open.back());
        continue;
      }
      if (c == ']' || c == '}') {
        if (!open.empty()) open.pop_back();
        ++i_;
        continue;
      }
      if (c == ',' && !open.empty() && open.back().bracket == '{') {
        ++i_;
        inline_key(open.back());
        continue;
      }
      ++i_;
    }
  }

  // After '{' or ',' in an inline table: its next key (if any) sets the depth of its value.
  template <class Open>
  void inline_key(Open& table) {
    while (peek() == ' ' || peek() == '\t') ++i_;
    if (peek() == '}' || peek() == '\n' || done()) return;
    const int components = key('=');
    table.value_depth = table.depth + components;
    note(table.value_depth);
    if (peek() == '=') ++i_;
  }

  std::string_view s_;
  int limit_;
  std::size_t i_ = 0;
  int line_ = 1;
  int header_ = 0;
  TomlNesting result_;
};

}  // namespace

TomlNesting toml_nesting(std::string_view text, int limit) {
  return Scanner(text, limit).run();
}

}  // namespace gpf
