#include <gtest/gtest.h>

#include <cstring>

#include "gltf/accessor.h"
#include "gltf/json_number.h"
#include "test_util.h"

namespace tdct::gltf {
namespace {

using nlohmann::json;

template <typename T>
int add_view(Document& doc, const std::vector<T>& values) {
  return add_buffer_view(doc, values.data(), values.size() * sizeof(T));
}

int add_accessor(Document& doc, json accessor) {
  doc.json["accessors"].push_back(std::move(accessor));
  return int(doc.json["accessors"].size() - 1);
}

TEST(Accessor, ComponentTypesFollowTheNormalizationRules) {
  Document doc;
  const int bytes = add_view(doc, std::vector<int8_t>{-128, -127, 0, 127});
  const int ubytes = add_view(doc, std::vector<uint8_t>{0, 51, 255, 7});
  const int shorts = add_view(doc, std::vector<int16_t>{-32768, 0, 32767, 1000});
  const int ushorts = add_view(doc, std::vector<uint16_t>{0, 65535, 3, 9});
  const int uints = add_view(doc, std::vector<uint32_t>{0, 70000});
  auto accessor = [&](int view, int type, bool normalized, int count) {
    return add_accessor(doc, {{"bufferView", view}, {"componentType", type}, {"normalized", normalized},
                              {"count", count}, {"type", "SCALAR"}});
  };
  EXPECT_EQ((std::vector<float>{-1, -1, 0, 1}), read_accessor_floats(doc, accessor(bytes, 5120, true, 4)));
  EXPECT_EQ((std::vector<float>{-128, -127, 0, 127}), read_accessor_floats(doc, accessor(bytes, 5120, false, 4)));
  EXPECT_EQ((std::vector<float>{0, 0.2f, 1, 7 / 255.0f}), read_accessor_floats(doc, accessor(ubytes, 5121, true, 4)));
  EXPECT_EQ((std::vector<float>{-1, 0, 1, 1000 / 32767.0f}), read_accessor_floats(doc, accessor(shorts, 5122, true, 4)));
  EXPECT_EQ((std::vector<float>{-32768, 0, 32767, 1000}), read_accessor_floats(doc, accessor(shorts, 5122, false, 4)));
  EXPECT_EQ((std::vector<float>{0, 1, 3 / 65535.0f, 9 / 65535.0f}), read_accessor_floats(doc, accessor(ushorts, 5123, true, 4)));
  EXPECT_EQ((std::vector<float>{0, 70000}), read_accessor_floats(doc, accessor(uints, 5125, false, 2)));
  EXPECT_EQ((std::vector<uint32_t>{0, 70000}), read_indices(doc, accessor(uints, 5125, false, 2)));
  EXPECT_EQ((std::vector<uint32_t>{0, 65535, 3, 9}), read_indices(doc, accessor(ushorts, 5123, false, 4)));
  EXPECT_EQ((std::vector<uint32_t>{0, 51, 255, 7}), read_indices(doc, accessor(ubytes, 5121, false, 4)));
  EXPECT_THROW(read_indices(doc, accessor(bytes, 5120, false, 4)), Error);
}

TEST(Accessor, ByteStrideAndMatrixColumnPaddingAreHonoured) {
  Document doc;
  // Interleaved: VEC2 float then an unused float, stride 12.
  const int view = add_view(doc, std::vector<float>{1, 2, -9, 3, 4, -9, 5, 6, -9});
  doc.json["bufferViews"][view]["byteStride"] = 12;
  const int vec2 = add_accessor(doc, {{"bufferView", view}, {"componentType", 5126}, {"count", 3}, {"type", "VEC2"}});
  EXPECT_EQ((std::vector<float>{1, 2, 3, 4, 5, 6}), read_accessor_floats(doc, vec2));
  const int shifted = add_accessor(
      doc, {{"bufferView", view}, {"byteOffset", 4}, {"componentType", 5126}, {"count", 3}, {"type", "SCALAR"}});
  EXPECT_EQ((std::vector<float>{2, 4, 6}), read_accessor_floats(doc, shifted));

  // MAT2 of unsigned bytes: each 2-byte column starts on a 4-byte boundary.
  const int mat_view = add_view(doc, std::vector<uint8_t>{1, 2, 0, 0, 3, 4, 0, 0});
  const int mat2 = add_accessor(doc, {{"bufferView", mat_view}, {"componentType", 5121}, {"count", 1}, {"type", "MAT2"}});
  EXPECT_EQ((std::vector<float>{1, 2, 3, 4}), read_accessor_floats(doc, mat2));
}

TEST(Accessor, SparseValuesApplyOnTopOfBaseOrZeros) {
  Document doc;
  const int base = add_view(doc, std::vector<float>{0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3});
  const int indices = add_view(doc, std::vector<uint16_t>{1, 3});
  const int values = add_view(doc, std::vector<float>{10, 11, 12, 30, 31, 32});
  const json sparse = {{"count", 2},
                       {"indices", {{"bufferView", indices}, {"componentType", 5123}}},
                       {"values", {{"bufferView", values}}}};
  const int with_base = add_accessor(
      doc, {{"bufferView", base}, {"componentType", 5126}, {"count", 4}, {"type", "VEC3"}, {"sparse", sparse}});
  EXPECT_EQ((std::vector<float>{0, 0, 0, 10, 11, 12, 2, 2, 2, 30, 31, 32}), read_accessor_floats(doc, with_base));
  const int on_zeros = add_accessor(doc, {{"componentType", 5126}, {"count", 4}, {"type", "VEC3"}, {"sparse", sparse}});
  EXPECT_EQ((std::vector<float>{0, 0, 0, 10, 11, 12, 0, 0, 0, 30, 31, 32}), read_accessor_floats(doc, on_zeros));
  const int zeros = add_accessor(doc, {{"componentType", 5126}, {"count", 2}, {"type", "VEC2"}});
  EXPECT_EQ((std::vector<float>(4, 0.0f)), read_accessor_floats(doc, zeros));

  json bad_sparse = sparse;
  const int bad_indices = add_view(doc, std::vector<uint16_t>{1, 4});
  bad_sparse["indices"]["bufferView"] = bad_indices;
  const int out_of_range = add_accessor(doc, {{"componentType", 5126}, {"count", 4}, {"type", "VEC3"}, {"sparse", bad_sparse}});
  EXPECT_THROW(read_accessor_floats(doc, out_of_range), Error);
  EXPECT_THROW(validate_accessor(doc, out_of_range), Error);
}

TEST(Accessor, RangesAreChecked) {
  Document doc;
  const int view = add_view(doc, std::vector<float>{1, 2, 3, 4});
  const int too_many = add_accessor(doc, {{"bufferView", view}, {"componentType", 5126}, {"count", 2}, {"type", "VEC3"}});
  const int offset = add_accessor(
      doc, {{"bufferView", view}, {"byteOffset", 8}, {"componentType", 5126}, {"count", 1}, {"type", "VEC3"}});
  const int no_view = add_accessor(doc, {{"bufferView", 7}, {"componentType", 5126}, {"count", 1}, {"type", "VEC3"}});
  const int bad_type = add_accessor(doc, {{"bufferView", view}, {"componentType", 5124}, {"count", 1}, {"type", "SCALAR"}});
  for (int accessor : {too_many, offset, no_view, bad_type, 99, -1})
    EXPECT_THROW(read_accessor_floats(doc, accessor), Error) << accessor;
  doc.json["bufferViews"][view]["byteLength"] = 1 << 20;  // view claims more than the buffer holds
  const int in_view = add_accessor(doc, {{"bufferView", view}, {"componentType", 5126}, {"count", 1}, {"type", "VEC3"}});
  EXPECT_THROW(read_accessor_floats(doc, in_view), Error);
}

TEST(Accessor, AddedFloatAccessorsCarryExactMinMax) {
  Document doc;
  const std::vector<float> data = {0.1f, -2.7f, 1e-7f, 0.3f, 5.5f, -1e-7f};
  const int with_view = add_float_accessor(doc, data.data(), 2, "VEC3", true, true);
  const int without_view = add_float_accessor(doc, data.data(), 2, "VEC3", false, true);
  const int plain = add_float_accessor(doc, data.data(), 6, "SCALAR", true, false);
  // Through text and back, as a reader sees it.
  const json reparsed = json::parse(doc.json.dump());
  const json& acc = reparsed["accessors"][with_view];
  const std::vector<float> expected_min = {0.1f, -2.7f, -1e-7f}, expected_max = {0.3f, 5.5f, 1e-7f};
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(expected_min[k], float(acc["min"][k].get<double>()));
    EXPECT_EQ(expected_max[k], float(acc["max"][k].get<double>()));
  }
  // Printed in the shortest form that reads back as the same float32, not as the widened double.
  EXPECT_EQ(dump_json(doc.json["accessors"][with_view]["min"]), "[0.1,-2.7,-1e-07]");
  EXPECT_EQ(dump_json(doc.json["accessors"][with_view]["max"]), "[0.3,5.5,1e-07]");
  EXPECT_EQ(data, read_accessor_floats(doc, with_view));
  EXPECT_FALSE(reparsed["accessors"][without_view].contains("bufferView"));
  EXPECT_EQ(reparsed["accessors"][with_view]["min"], reparsed["accessors"][without_view]["min"]);
  EXPECT_FALSE(reparsed["accessors"][plain].contains("min"));
  const float bad[3] = {0, std::numeric_limits<float>::quiet_NaN(), 0};
  EXPECT_THROW(add_float_accessor(doc, bad, 1, "VEC3", true, true), Error);
  EXPECT_THROW(add_float_accessor(doc, data.data(), 1, "VEC5", true, true), Error);
}

TEST(Accessor, IndexAccessorsAvoidThePrimitiveRestartValue) {
  Document doc;
  const std::vector<uint32_t> small = {0, 65534, 2};
  const std::vector<uint32_t> large = {0, 65535, 2};
  const int a = add_index_accessor(doc, small.data(), small.size());
  const int b = add_index_accessor(doc, large.data(), large.size());
  EXPECT_EQ(5123, doc.json["accessors"][a]["componentType"].get<int>());
  EXPECT_EQ(5125, doc.json["accessors"][b]["componentType"].get<int>());
  EXPECT_EQ(small, read_indices(doc, a));
  EXPECT_EQ(large, read_indices(doc, b));
}

}  // namespace
}  // namespace tdct::gltf
