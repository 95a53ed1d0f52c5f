#include "testgen/sequence_file.h"

#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace tdct::testgen {
namespace {

constexpr char kMagic[4] = {'T', 'D', 'S', 'Q'};
constexpr uint32_t kVersion = 1;
constexpr size_t kHeaderBytes = 20;

bool host_is_little_endian() {
  const uint32_t one = 1;
  unsigned char first_byte;
  std::memcpy(&first_byte, &one, 1);
  return first_byte == 1;
}

// Floats and u32 are both 4-byte words: on big-endian hosts swap each word in place.
void swap_words_if_big_endian(void* data, size_t word_count) {
  if (host_is_little_endian()) return;
  auto* bytes = static_cast<unsigned char*>(data);
  for (size_t i = 0; i < word_count; ++i, bytes += 4) {
    std::swap(bytes[0], bytes[3]);
    std::swap(bytes[1], bytes[2]);
  }
}

void put_u32(unsigned char* out, uint32_t value) {
  for (int i = 0; i < 4; ++i) out[i] = static_cast<unsigned char>(value >> (8 * i));
}

uint32_t get_u32(const unsigned char* in) {
  return uint32_t(in[0]) | uint32_t(in[1]) << 8 | uint32_t(in[2]) << 16 | uint32_t(in[3]) << 24;
}

// Expected file size for the header's counts; 64-bit, so no count combination can overflow.
uint64_t file_size_for(uint64_t vertices, uint64_t frames, uint64_t triangles) {
  return kHeaderBytes + vertices * frames * 3 * sizeof(float) + triangles * 3 * sizeof(uint32_t);
}

// Describes the first triangle index that is not below vertex_count; empty if all are valid.
std::string bad_index_message(const std::vector<uint32_t>& triangles, uint32_t vertex_count) {
  for (size_t i = 0; i < triangles.size(); ++i)
    if (triangles[i] >= vertex_count)
      return "triangle " + std::to_string(i / 3) + " references vertex " + std::to_string(triangles[i]) +
             " but there are only " + std::to_string(vertex_count);
  return {};
}

template <class T>
void write_words(std::ofstream& out, const std::vector<T>& words) {
  static_assert(sizeof(T) == 4, "tdseq stores 4-byte words");
  if (host_is_little_endian()) {
    out.write(reinterpret_cast<const char*>(words.data()), std::streamsize(words.size() * 4));
  } else {
    std::vector<T> swapped = words;
    swap_words_if_big_endian(swapped.data(), swapped.size());
    out.write(reinterpret_cast<const char*>(swapped.data()), std::streamsize(swapped.size() * 4));
  }
}

}  // namespace

void write_sequence_file(const MeshSequence& sequence, const std::string& path) {
  const size_t expected_floats = size_t(sequence.frame_count) * sequence.vertex_count * 3;
  if (sequence.positions.size() != expected_floats)
    throw std::invalid_argument("write_sequence_file: " + std::to_string(sequence.positions.size()) +
                                " position floats, expected frames * vertices * 3 = " +
                                std::to_string(expected_floats));
  if (sequence.triangles.size() % 3 != 0)
    throw std::invalid_argument("write_sequence_file: triangle index count " +
                                std::to_string(sequence.triangles.size()) + " is not a multiple of 3");
  const std::string bad_index = bad_index_message(sequence.triangles, sequence.vertex_count);
  if (!bad_index.empty()) throw std::invalid_argument("write_sequence_file: " + bad_index);

  unsigned char header[kHeaderBytes];
  std::memcpy(header, kMagic, 4);
  put_u32(header + 4, kVersion);
  put_u32(header + 8, sequence.vertex_count);
  put_u32(header + 12, sequence.frame_count);
  put_u32(header + 16, uint32_t(sequence.triangles.size() / 3));

  // Write next to the target and rename, so readers never see a half-written file.
  const std::string temp_path = path + ".tmp";
  {
    std::ofstream out(temp_path, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("write_sequence_file: cannot create " + temp_path);
    out.write(reinterpret_cast<const char*>(header), kHeaderBytes);
    write_words(out, sequence.positions);
    write_words(out, sequence.triangles);
    out.close();
    if (!out) {
      std::remove(temp_path.c_str());
      throw std::runtime_error("write_sequence_file: write to " + temp_path + " failed");
    }
  }
  if (std::rename(temp_path.c_str(), path.c_str()) != 0) {
    std::remove(temp_path.c_str());
    throw std::runtime_error("write_sequence_file: cannot rename " + temp_path + " to " + path);
  }
}

MeshSequence read_sequence_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw std::runtime_error("read_sequence_file: cannot open " + path);
  const uint64_t actual_size = uint64_t(in.tellg());
  in.seekg(0);

  unsigned char header[kHeaderBytes];
  if (actual_size < kHeaderBytes || !in.read(reinterpret_cast<char*>(header), kHeaderBytes))
    throw std::runtime_error("read_sequence_file: " + path + " is shorter than the 20-byte header");
  if (std::memcmp(header, kMagic, 4) != 0)
    throw std::runtime_error("read_sequence_file: " + path + " is not a .tdseq file (no TDSQ magic)");
  const uint32_t version = get_u32(header + 4);
  if (version != kVersion)
    throw std::runtime_error("read_sequence_file: " + path + " has unsupported version " + std::to_string(version));

  MeshSequence sequence;
  sequence.vertex_count = get_u32(header + 8);
  sequence.frame_count = get_u32(header + 12);
  const uint32_t triangle_count = get_u32(header + 16);
  const uint64_t expected_size = file_size_for(sequence.vertex_count, sequence.frame_count, triangle_count);
  if (actual_size != expected_size)
    throw std::runtime_error("read_sequence_file: " + path + " is " + std::to_string(actual_size) +
                             " bytes but its header (" + std::to_string(sequence.vertex_count) + " vertices, " +
                             std::to_string(sequence.frame_count) + " frames, " + std::to_string(triangle_count) +
                             " triangles) needs " + std::to_string(expected_size));

  // Sizes are now known to match the file, so these allocations are bounded by its length.
  sequence.positions.resize(size_t(sequence.frame_count) * sequence.vertex_count * 3);
  sequence.triangles.resize(size_t(triangle_count) * 3);
  in.read(reinterpret_cast<char*>(sequence.positions.data()), std::streamsize(sequence.positions.size() * 4));
  in.read(reinterpret_cast<char*>(sequence.triangles.data()), std::streamsize(sequence.triangles.size() * 4));
  if (!in) throw std::runtime_error("read_sequence_file: read error in " + path);
  swap_words_if_big_endian(sequence.positions.data(), sequence.positions.size());
  swap_words_if_big_endian(sequence.triangles.data(), sequence.triangles.size());
  const std::string bad_index = bad_index_message(sequence.triangles, sequence.vertex_count);
  if (!bad_index.empty()) throw std::runtime_error("read_sequence_file: " + path + ": " + bad_index);
  return sequence;
}

}  // namespace tdct::testgen
