#include "scene/scene_messages.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <optional>
#include <sstream>
#include <vector>

namespace gpf::scene_detail {
namespace {

// Optimal string alignment distance, case-insensitive: a swapped pair of letters counts once,
// which is the most common typo in key names.
int edit_distance(std::string_view a, std::string_view b) {
  const size_t n = a.size(), m = b.size();
  std::vector<std::vector<int>> d(n + 1, std::vector<int>(m + 1));
  for (size_t i = 0; i <= n; ++i) d[i][0] = int(i);
  for (size_t j = 0; j <= m; ++j) d[0][j] = int(j);
  auto lower = [](char c) { return char(std::tolower(static_cast<unsigned char>(c))); };
  for (size_t i = 1; i <= n; ++i)
    for (size_t j = 1; j <= m; ++j) {
      const int cost = lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && lower(a[i - 1]) == lower(b[j - 2]) &&
          lower(a[i - 2]) == lower(b[j - 1]))
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[n][m];
}

// The closest candidate if it is close enough to be a plausible typo.
std::optional<std::string_view> closest(std::string_view word,
                                        const std::vector<std::string_view>& candidates) {
  const int limit = word.size() <= 4 ? 1 : 2;
  std::optional<std::string_view> best;
  int best_distance = limit + 1;
  for (auto c : candidates) {
    const int dist = edit_distance(word, c);
    if (dist < best_distance) best_distance = dist, best = c;
  }
  return best;
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (size_t i = 0; i < items.size(); ++i) out += (i ? ", " : "") + items[i];
  return out;
}

std::string allowed_sections_text() {
  std::vector<std::string> names;
  for (const auto& s : schema::sections())
    if (!s.name.empty()) names.push_back(fmt::format("[{}]", s.name));
  names.push_back(fmt::format("[{}]", kSweepSection));
  return "allowed sections: " + join(names);
}

// "did you mean ...?" for a key not found in `section`: the same name in another section first
// (a key put under the wrong header), then a near miss within the section.
std::string suggestion_for_key(const SectionSpec& section, std::string_view key) {
  for (const auto& s : schema::sections())
    if (&s != &section && find_key(s, key)) {
      if (s.name.empty()) return fmt::format(" ({} belongs at the top level)", key);
      return fmt::format(" (did you mean {}? {} belongs in [{}])", full_key(s.name, key), key,
                         s.name);
    }
  std::vector<std::string_view> candidates;
  for (const auto& k : section.keys) candidates.push_back(k.key);
  if (auto c = closest(key, candidates))
    return fmt::format(" (did you mean {}?)", full_key(section.name, *c));
  return "";
}

}  // namespace

std::string allowed_keys_text(const SectionSpec& section) {
  std::vector<std::string> keys;
  for (const auto& k : section.keys) keys.emplace_back(k.key);
  if (section.name.empty()) {
    for (const auto& s : schema::sections())
      if (!s.name.empty()) keys.push_back(fmt::format("[{}]", s.name));
    keys.push_back(fmt::format("[{}]", kSweepSection));
    return "allowed at the top level: " + join(keys);
  }
  return fmt::format("allowed keys in [{}]: {}", section.name, join(keys));
}

std::string unknown_key_message(const SectionSpec& section, std::string_view key) {
  return fmt::format("unknown key {}{}; {}", full_key(section.name, key),
                     suggestion_for_key(section, key), allowed_keys_text(section));
}

std::string unknown_section_message(std::string_view name) {
  std::vector<std::string_view> candidates;
  for (const auto& s : schema::sections())
    if (!s.name.empty()) candidates.push_back(s.name);
  candidates.push_back(kSweepSection);
  std::string hint;
  if (auto c = closest(name, candidates)) hint = fmt::format(" (did you mean [{}]?)", *c);
  return fmt::format("unknown section [{}]{}; {}", name, hint, allowed_sections_text());
}

std::string type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a floating-point number";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time";
    case toml::node_type::date_time:
      return "a date-time";
    default:
      return "nothing";
  }
}

// The characters of a one-line value in the document it was parsed from ("" if not available):
// users recognise what they typed, where a re-printed 0.95 would read 0.94999999999999996.
std::string source_text(const toml::node& node, std::string_view doc) {
  const toml::source_region& r = node.source();
  if (r.begin.line == 0 || r.end.line != r.begin.line || r.end.column <= r.begin.column) return {};
  size_t start = 0;
  for (toml::source_index line = 1; line < r.begin.line; ++line) {
    start = doc.find('\n', start);
    if (start == std::string_view::npos) return {};
    ++start;
  }
  std::string_view line = doc.substr(start, doc.find('\n', start) - start);
  // Columns count code points; only for plain ASCII lines are they byte offsets.
  if (std::any_of(line.begin(), line.end(),
                  [](char c) { return static_cast<unsigned char>(c) >= 0x80; }))
    return {};
  if (r.end.column - 1 > line.size()) return {};
  return std::string(line.substr(r.begin.column - 1, r.end.column - r.begin.column));
}

// The value as written, on one line and short enough for a message.
std::string value_text(const toml::node& node, std::string_view doc) {
  std::string s = source_text(node, doc);
  if (s.empty()) {
    std::ostringstream os;
    os << toml::node_view<const toml::node>{&node};
    s = os.str();
  }
  std::replace(s.begin(), s.end(), '\n', ' ');
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

}  // namespace gpf::scene_detail
