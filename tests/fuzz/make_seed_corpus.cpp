// Writes the stream fuzzer's seed corpus: encoder output for small testgen sequences of every kind, with and
// without DCT blocks, the paper preset, an extra normal channel, and (format 2.0) several vertex ranges. Run once and
// commit the files:
//   make_seed_corpus tests/fuzz/corpus/stream
// (the golden streams tests/codec/golden/golden_v1_0_grid.tdct and golden_v2_0_grid.tdct are copied next to them by
// hand: the 1.0 one is the seed of the version 1.0 paths, which the encoder no longer writes).
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "tdct_encoder.h"
#include "testgen/animation_generator.h"

namespace {

void write(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  std::printf("%s: %zu bytes\n", path.c_str(), bytes.size());
}

tdct::EncoderParams fixed_step(tdct::EncoderParams p, uint32_t block_length) {
  p.step_mode = tdct::StepMode::Fixed;
  p.step_relative = 1e-3;
  p.block_length = block_length;
  p.clusters = 6;
  return p;
}

// Unit directions from the centroid of each frame: a plausible normal channel.
tdct::DirectionSequence radial_normals(const tdct::MeshSequence& s) {
  tdct::DirectionSequence d;
  d.values.resize(s.positions.size());
  for (uint32_t f = 0; f < s.frame_count; ++f) {
    const float* p = s.frame(f);
    double c[3] = {0, 0, 0};
    for (uint32_t v = 0; v < s.vertex_count; ++v)
      for (int k = 0; k < 3; ++k) c[k] += p[3 * v + k] / s.vertex_count;
    for (uint32_t v = 0; v < s.vertex_count; ++v) {
      double r[3], n = 0;
      for (int k = 0; k < 3; ++k) n += (r[k] = p[3 * v + k] - c[k]) * r[k];
      n = n > 0 ? std::sqrt(n) : 1;
      for (int k = 0; k < 3; ++k) d.values[(size_t(f) * s.vertex_count + v) * 3 + k] = float(r[k] / n);
    }
  }
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 1;
  }
  const std::string dir = argv[1];
  for (tdct::testgen::Kind kind : tdct::testgen::all_kinds()) {
    tdct::testgen::GeneratorOptions g;
    g.kind = kind;
    g.target_vertices = 120;
    g.frames = 13;
    tdct::MeshSequence seq = tdct::testgen::generate(g);
    tdct::EncoderInput input;
    input.positions = &seq;
    const std::string name = dir + "/" + tdct::testgen::kind_name(kind);
    write(name + ".tdct", tdct::encode(input, fixed_step(tdct::default_preset(), 0)).stream);
    write(name + "-blocks4.tdct", tdct::encode(input, fixed_step(tdct::default_preset(), 4)).stream);
    // Three vertex ranges: the ranges' substreams, their map shares and prediction restarting at a range's start.
    tdct::EncoderParams ranged = fixed_step(tdct::default_preset(), 4);
    ranged.range_starts = {seq.vertex_count / 4, seq.vertex_count / 2};
    ranged.coefficient_prediction = kind == tdct::testgen::Kind::ClothWave;
    write(name + "-ranges3.tdct", tdct::encode(input, ranged).stream);
    // Format 2.1: a coded temporal basis per block (range 0's layer 0 carries it), with the three ranges.
    tdct::EncoderParams basis = ranged;
    basis.transform = tdct::Transform::CodedBasis;
    write(name + "-basis.tdct", tdct::encode(input, basis).stream);
    if (kind == tdct::testgen::Kind::ArticulatedLimbs) {
      tdct::EncoderParams paper = tdct::paper_preset();
      paper.clusters = 6;
      write(name + "-paper.tdct", tdct::encode(input, paper).stream);
      tdct::DirectionSequence normals = radial_normals(seq);
      input.directions.push_back(&normals);
      write(name + "-normals.tdct", tdct::encode(input, fixed_step(tdct::default_preset(), 0)).stream);
    }
  }
  return 0;
}
