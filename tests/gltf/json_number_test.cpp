// Floats written into the JSON read back as the same binary32 and take the fewest digits that do.
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>

#include "gltf/json_number.h"

namespace tdct::gltf {
namespace {

using nlohmann::json;

std::string text(float value) { return dump_json(float_json(value)); }

float through_text(float value) { return json::parse(text(value)).get<float>(); }

TEST(JsonNumber, KnownValuesPrintShortest) {
  EXPECT_EQ(text(26.682174682617188f), "26.682175");  // was printed as the widened double
  EXPECT_EQ(text(0.1f), "0.1");
  EXPECT_EQ(text(-2.7f), "-2.7");
  EXPECT_EQ(text(2.0f), "2");
  EXPECT_EQ(text(-3.0f), "-3");
  EXPECT_EQ(text(0.0f), "0");
  EXPECT_EQ(text(-0.0f), "-0.0");
  EXPECT_EQ(text(1e-7f), "1e-07");
  EXPECT_EQ(text(std::numeric_limits<float>::max()), "3.4028235e+38");
  EXPECT_EQ(text(std::numeric_limits<float>::denorm_min()), "1e-45");
  EXPECT_EQ(text(16777216.0f), "16777216");
  EXPECT_EQ(dump_json(float_array_json(std::vector<float>{0.5f, 1.0f}.data(), 2)), "[0.5,1]");
  EXPECT_THROW(float_json(std::numeric_limits<float>::infinity()), std::invalid_argument);
  EXPECT_THROW(float_json(std::numeric_limits<float>::quiet_NaN()), std::invalid_argument);
}

// Random bit patterns over the whole finite range (normals, subnormals, integers), plus every float near a few
// magnitudes glTF files use: each reads back bit-identical and is no longer than the shortest round-trip form
// std::to_chars gives (-0 prints as "-0.0").
TEST(JsonNumber, EveryPrintedFloatRoundTripsInTheShortestForm) {
  std::mt19937 rng(16);
  size_t checked = 0;
  auto check = [&](float value) {
    if (!std::isfinite(value)) return;
    const float back = through_text(value);
    uint32_t a, b;
    std::memcpy(&a, &value, 4);
    std::memcpy(&b, &back, 4);
    ASSERT_EQ(a, b) << text(value);
    char shortest[64];
    const auto end = std::to_chars(shortest, shortest + sizeof(shortest), value).ptr;
    ASSERT_LE(text(value).size(), size_t(end - shortest) + (value == 0 ? 2 : 0)) << value;
    ++checked;
  };
  for (int i = 0; i < 200000; ++i) {
    const uint32_t bits = uint32_t(rng());
    float value;
    std::memcpy(&value, &bits, 4);
    check(value);
  }
  for (float around : {1.0f, 0.001f, 26.682175f, 1000.0f, 1e-30f}) {
    float value = around;
    for (int i = 0; i < 2000; ++i) value = std::nextafter(value, 2 * around), check(value), check(-value);
  }
  EXPECT_GT(checked, size_t(200000));
}

TEST(JsonNumber, RoundSignificant) {
  EXPECT_EQ(dump_json(round_significant(0.00041237789, 6)), "0.000412378");
  EXPECT_EQ(round_significant(0.0, 6), 0.0);
  EXPECT_EQ(dump_json(round_significant(1.7320508075688772, 4)), "1.732");
}

// Without floating-point numbers the text is nlohmann's, compact and indented; with them it parses back to the
// same values, each double in its shortest form.
TEST(JsonNumber, DumpMatchesNlohmannExceptForDoubles) {
  const json plain = json::parse(R"({"asset":{"version":"2.0","extras":{"q\"uote":"\u00e9\n","e":{},"a":[]}},
    "nodes":[{"name":"n","children":[1,2]},{"mesh":0}],"flag":true,"none":null,"big":18446744073709551615,"neg":-3})");
  EXPECT_EQ(dump_json(plain), plain.dump());
  EXPECT_EQ(dump_json(plain, 2), plain.dump(2));
  const json floats = json::parse(R"({"a":[25.930199,0.1,1.0,-0.0,1e-07,1e+300,-2.5e-300],"b":{"c":[[3.5]]}})");
  EXPECT_EQ(dump_json(floats), R"({"a":[25.930199,0.1,1.0,-0.0,1e-07,1e+300,-2.5e-300],"b":{"c":[[3.5]]}})");
  EXPECT_EQ(json::parse(dump_json(floats, 2)), floats);
  EXPECT_EQ(json::parse(dump_json(floats)), floats);
  EXPECT_NE(json(25.930199).dump(), "25.930199");  // why dump_json exists (nlohmann 3.11: 25.930199000000002)
}

}  // namespace
}  // namespace tdct::gltf
