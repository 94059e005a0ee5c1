// The shared vocabulary: every name parses back to its value, and an unknown one is refused with
// the allowed names listed.
#include <gtest/gtest.h>

#include <set>
#include <stdexcept>
#include <string>

#include "common/channel_bins.hpp"
#include "common/vocabulary.hpp"

namespace gpf {
namespace {

template <class E>
void expect_round_trip() {
  std::set<std::string_view> names;
  for (const auto& [value, name] : NameTable<E>::entries) {
    EXPECT_EQ(from_name<E>(name), value) << name;
    EXPECT_EQ(name_of(value), name);
    EXPECT_TRUE(names.insert(name).second) << "the name " << name << " is listed twice";
    std::string quoted = "\"";
    quoted += name;
    quoted += '"';
    EXPECT_NE(allowed_names<E>().find(quoted), std::string::npos);
  }
  EXPECT_FALSE(from_name<E>("no such name"));
}

TEST(Vocabulary, EveryNameRoundTrips) {
  expect_round_trip<BoundaryY>();
  expect_round_trip<ColorBy>();
  expect_round_trip<ColormapChoice>();
  expect_round_trip<CameraKind>();
  expect_round_trip<WallSide>();
  expect_round_trip<PanelKind>();
  expect_round_trip<GlBackend>();
  expect_round_trip<FluctuationMean>();
  expect_round_trip<WaveFrame>();
}

TEST(Vocabulary, AnUnknownNameListsTheAllowedOnes) {
  EXPECT_EQ(allowed_names<WallSide>(), "\"bottom\" or \"top\"");
  EXPECT_EQ(allowed_names<GlBackend>(), "\"auto\", \"osmesa\" or \"egl\"");
  try {
    parse_choice<CameraKind>("zoom");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "\"zoom\" is not a camera; allowed: \"channel\", \"window\" or \"wall\"");
  }
}

// Bins are strips of height W / bins from y = 0; centres on a wall or beyond fall into the edge
// bins.
TEST(ChannelBins, HeightsFallIntoTheirStrips) {
  EXPECT_EQ(bin_index(0.0, 31, 18), 0);
  EXPECT_EQ(bin_index(31.0 / 18 - 1e-12, 31, 18), 0);
  EXPECT_EQ(bin_index(31.0 / 18 + 1e-12, 31, 18), 1);
  EXPECT_EQ(bin_index(30.99, 31, 18), 17);
  EXPECT_EQ(bin_index(31.0, 31, 18), 17);
  EXPECT_EQ(bin_index(-0.1, 31, 18), 0);
}

}  // namespace
}  // namespace gpf
