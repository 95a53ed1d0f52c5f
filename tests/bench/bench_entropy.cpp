// tdct_bench_entropy: today's adaptive binary range decoder against the static-table rANS prototype
// (src/decoder/rans_coder.h, rans_syntax.h; design in src/decoder/rans_coder.md) on the same symbols of real
// streams, one thread.
//
// Inputs (as tdct_bench_decode_vs_meshopt): Cow and Horse gallop (../shared/corpus/classic, read_morph_sequence)
// and the generated Dance-sized articulated-limbs animation (7061 V x 201 F), each encoded with the default
// preset. The stream bytes are not changed: the bench decodes each stream's layers with the decoder's own syntax
// (tdct_syntax.h) into the decoder's data (labels, maps, end-of-block counts, float coefficient rows), checks them
// by re-encoding them with the binary coder (must give the stream's layer bytes back), and then codes the same
// end-of-block counts and coefficients as rANS tokens, one unit per layer (tables once, in layer 0), labels and
// maps staying binary in a unit of their own.
//
// Timed (median of --runs alternating runs, CPU time of the one thread (CLOCK_THREAD_CPUTIME_ID), all output
// buffers allocated outside):
//  - binary, whole entropy layer: every layer's range decode as tdct_decode does it (side information, end of
//    block, coefficients into float rows; CRC not included);
//  - binary, side information only: layer 0's labels and affine maps (so binary coefficients = the difference);
//  - rANS: every layer's unit (tables read and slot tables built, end of block, coefficients into float rows),
//    checked bit-identical to the binary decode's rows;
//  - the side information alone as its own binary unit (what an entropy_coder = 1 stream would decode binary).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <new>
#include <string>
#include <thread>
#include <vector>

#include "bench_common.h"
#include "gltf/document.h"
#include "gltf/morph_sequence_writer.h"
#include "rans_coder.h"
#include "rans_encoder.h"
#include "rans_syntax.h"
#include "tdct_decoder.h"
#include "tdct_encoder.h"
#include "tdct_format.h"
#include "tdct_header.h"
#include "tdct_prediction.h"
#include "tdct_syntax.h"
#include "testgen/animation_generator.h"

#ifndef TDCT_BENCH_CORPUS_DIR
#define TDCT_BENCH_CORPUS_DIR "../shared/corpus"
#endif

namespace {

using namespace tdct_bench;
using tdct::format::Header;

struct Options {
  std::string corpus_dir = TDCT_BENCH_CORPUS_DIR;
  std::string out_path;
  bool quick = false;
  int runs = 21;
  uint32_t vertices = 7061, frames = 201;
};

[[noreturn]] void usage(int status) {
  std::fprintf(status ? stderr : stdout,
               "usage: tdct_bench_entropy [--quick] [--runs N] [--corpus DIR] [--out FILE.md]\n"
               "  --quick   smoke run: a 1500 V x 40 F generated animation only, 5 runs; checks the rANS symbols\n"
               "  --runs N  timed runs of each decoder (default 21)\n");
  std::exit(status);
}

Options parse_options(int argc, char** argv) {
  Options o;
  bool runs_given = false;
  for (Arguments args(argc, argv, usage); args.next();) {
    const std::string a = args.flag();
    if (a == "--quick") o.quick = true;
    else if (a == "--runs") {
      o.runs = std::atoi(args.value());
      runs_given = true;
      if (o.runs <= 0) usage(2);
    } else if (a == "--corpus") o.corpus_dir = args.value();
    else if (a == "--out") o.out_path = args.value();
    else if (a == "--help" || a == "-h") usage(0);
    else usage(2);
  }
  if (o.quick) {
    o.vertices = 1500;
    o.frames = 40;
    if (!runs_given) o.runs = 5;
  }
  return o;
}

// The decoder's models (tdct_decoder.cpp, Models), constructed afresh for each decode as the decoder does.
struct Models {
  tdct::LabelModels labels;
  tdct::AffineModels affine;
  tdct::EndOfBlockModels end_of_block[tdct::format::kMaxChannels];
  tdct::CoefficientModels coefficients[tdct::format::kMaxChannels];
};

// A stream's header and layers, and the buffers its entropy layer decodes into (the decoder's layout).
struct Stream {
  Header h;
  std::vector<const uint8_t*> layer_data;
  std::vector<uint32_t> layer_size;
  size_t width = 0;  // 3V
  uint32_t blocks = 0;

  uint16_t* eob_of(std::vector<uint16_t>& eob, uint32_t ch, uint32_t b) const {
    return eob.data() + (size_t(ch) * blocks + b) * width;
  }
  const uint16_t* eob_of(const std::vector<uint16_t>& eob, uint32_t ch, uint32_t b) const {
    return eob.data() + (size_t(ch) * blocks + b) * width;
  }
  size_t row_offset(uint32_t ch, uint32_t b, uint32_t band) const {
    return (size_t(ch) * h.coded_frames() + size_t(b) * h.block_length + band) * width;
  }
  bool predicted(uint32_t ch) const {
    return h.channels[ch].coefficient_prediction == tdct::format::kCoefficientsFromPrevious;
  }
};

struct Decoded {
  std::vector<uint16_t> labels, eob;
  std::vector<int32_t> affine;
  std::vector<uint32_t> coded;  // per (channel, block): the largest end of block
  std::vector<float> rows;
  // rANS only: per (channel, block) the vertices still coded at the current band (rans_syntax.h keep_active).
  std::vector<uint32_t> active, active_count;
  std::unique_ptr<Models> models{new Models()};

  explicit Decoded(const Stream& s)
      : labels(s.h.vertex_count), eob(size_t(s.h.channel_count) * s.blocks * s.width),
        affine(size_t(s.h.cluster_count) * s.h.coded_frames() * 12), coded(size_t(s.h.channel_count) * s.blocks),
        rows(size_t(s.h.channel_count) * s.h.coded_frames() * s.width),
        active(size_t(s.h.channel_count) * s.blocks * s.h.vertex_count),
        active_count(size_t(s.h.channel_count) * s.blocks) {}
  uint32_t* active_of(const Stream& s, uint32_t ch, uint32_t b) {
    return active.data() + (size_t(ch) * s.blocks + b) * s.h.vertex_count;
  }
};

// Format 2.0 with one vertex range (what run() encodes): layer 0 starts with the affine maps (the one range's
// share is every cluster), then the labels.
template <class IO>
void decode_side_information(IO& io, const Stream& s, Decoded& d) {
  int32_t identity[12];
  tdct::identity_quantized(s.h.affine_step_log2, identity);
  tdct::code_affine_maps(io, d.models->affine, s.h.affine_predictor, s.h.cluster_count, s.h.coded_frames(),
                         identity, d.affine.data());
  if (!io.failed) tdct::code_labels(io, d.models->labels, s.h.cluster_count, s.h.vertex_count, d.labels.data());
}

// The same through the binary encoder, from copies of d's values (the syntax takes them by non-const pointer).
void encode_side_information(tdct::EncodeIO& io, Models& m, const Stream& s, const Decoded& d) {
  int32_t identity[12];
  tdct::identity_quantized(s.h.affine_step_log2, identity);
  std::vector<int32_t> affine = d.affine;
  tdct::code_affine_maps(io, m.affine, s.h.affine_predictor, s.h.cluster_count, s.h.coded_frames(), identity,
                         affine.data());
  std::vector<uint16_t> labels = d.labels;
  tdct::code_labels(io, m.labels, s.h.cluster_count, s.h.vertex_count, labels.data());
}

void update_coded(const Stream& s, Decoded& d, uint32_t ch, uint32_t b) {
  const uint16_t* eob = s.eob_of(d.eob, ch, b);
  uint32_t n = 0;
  for (size_t i = 0; i < s.width; ++i) n = std::max<uint32_t>(n, eob[i]);
  d.coded[size_t(ch) * s.blocks + b] = n;
}

// Today's entropy decode of every layer, as tdct_decoder.cpp's decode_range for a one-range 2.0 stream (without
// the CRC check): every layer's substream starts with fresh contexts.
bool binary_decode(const Stream& s, Decoded& d, bool side_information_only) {
  for (uint32_t j = 0; j < s.h.layer_count; ++j) {
    new (d.models.get()) Models();
    tdct::RangeDecoder rc(s.layer_data[j], s.layer_size[j]);
    tdct::DecodeIO io{rc};
    if (j == 0) {
      decode_side_information(io, s, d);
      if (side_information_only) return !io.failed;
      for (uint32_t ch = 0; ch < s.h.channel_count && !io.failed; ++ch)
        for (uint32_t b = 0; b < s.blocks && !io.failed; ++b) {
          tdct::code_end_of_block(io, d.models->end_of_block[ch], s.h.vertex_count, s.h.block_frames(b),
                                  s.eob_of(d.eob, ch, b));
          update_coded(s, d, ch, b);
        }
    }
    for (uint32_t band = s.h.layers[j].first_band; band < s.h.layer_end_band(j) && !io.failed; ++band)
      for (uint32_t ch = 0; ch < s.h.channel_count; ++ch)
        for (uint32_t b = 0; b < s.blocks; ++b) {
          if (band >= d.coded[size_t(ch) * s.blocks + b]) continue;
          float* row = d.rows.data() + s.row_offset(ch, b, band);
          std::memset(row, 0, s.width * sizeof(float));
          tdct::code_band(io, d.models->coefficients[ch], band, s.h.vertex_count, s.eob_of(d.eob, ch, b),
                          band ? row - s.width : static_cast<const float*>(nullptr), row,
                          static_cast<const int32_t*>(nullptr), s.predicted(ch));
        }
    if (io.failed || rc.overrun()) return false;
  }
  return true;
}

// The decoded symbols as the encoder holds them: int32 rows (zero past each block's coded bands) and, with
// prediction, the coded differences.
struct Symbols {
  std::vector<int32_t> rows, residual;
};

Symbols symbols_of(const Stream& s, const Decoded& d) {
  Symbols y;
  y.rows.assign(d.rows.size(), 0);
  y.residual.assign(d.rows.size(), 0);
  for (uint32_t ch = 0; ch < s.h.channel_count; ++ch)
    for (uint32_t b = 0; b < s.blocks; ++b)
      for (uint32_t band = 0; band < d.coded[size_t(ch) * s.blocks + b]; ++band) {
        const size_t at = s.row_offset(ch, b, band);
        for (size_t i = 0; i < s.width; ++i) {
          y.rows[at + i] = int32_t(d.rows[at + i]);
          y.residual[at + i] = y.rows[at + i] - (i >= 3 && s.predicted(ch) ? int32_t(d.rows[at + i - 3]) : 0);
        }
      }
  return y;
}

// Re-encodes the decoded symbols with the binary coder (as tdct_encoder.cpp's StreamBuilder::build): must give
// the stream's layers back, which proves that the bench holds exactly the stream's symbols.
bool binary_reencode_matches(const Stream& s, const Decoded& d, const Symbols& y) {
  for (uint32_t j = 0; j < s.h.layer_count; ++j) {
    std::unique_ptr<Models> m(new Models());  // fresh contexts per substream (2.0)
    std::vector<uint8_t> bytes;
    tdct::RangeEncoder rc(&bytes);
    tdct::EncodeIO io{rc};
    if (j == 0) {
      encode_side_information(io, *m, s, d);
      for (uint32_t ch = 0; ch < s.h.channel_count; ++ch)
        for (uint32_t b = 0; b < s.blocks; ++b) {
          std::vector<uint16_t> eob(s.eob_of(d.eob, ch, b), s.eob_of(d.eob, ch, b) + s.width);
          tdct::code_end_of_block(io, m->end_of_block[ch], s.h.vertex_count, s.h.block_frames(b), eob.data());
        }
    }
    for (uint32_t band = s.h.layers[j].first_band; band < s.h.layer_end_band(j); ++band)
      for (uint32_t ch = 0; ch < s.h.channel_count; ++ch)
        for (uint32_t b = 0; b < s.blocks; ++b) {
          if (band >= s.h.block_frames(b)) continue;
          const size_t at = s.row_offset(ch, b, band);
          tdct::code_band(io, m->coefficients[ch], band, s.h.vertex_count, s.eob_of(d.eob, ch, b),
                          band ? &y.rows[at - s.width] : static_cast<const int32_t*>(nullptr),
                          const_cast<int32_t*>(&y.rows[at]), s.predicted(ch) ? &y.residual[at] : nullptr,
                          s.predicted(ch));
        }
    rc.finish();
    if (bytes.size() != s.layer_size[j] || std::memcmp(bytes.data(), s.layer_data[j], bytes.size()) != 0) return false;
  }
  return true;
}

// ---- The rANS prototype ------------------------------------------------------------------------------------

struct RansStream {
  bool side_in_rans = false;                    // labels and maps as tokens in layer 0's unit, else:
  std::vector<uint8_t> side_information;        // labels + maps, binary coded, its own unit
  std::vector<std::vector<uint8_t>> units;      // one per layer
  uint64_t table_bits = 0, present_tables = 0, coefficient_tokens = 0, eob_tokens = 0, escapes = 0;
  uint64_t raw_bits = 0;                        // signs and escape suffixes (tables not included)
  uint64_t side_tokens = 0, side_raw_bits = 0;  // of which labels and maps (side_in_rans)
  uint64_t bytes() const {
    uint64_t n = side_information.size();
    for (const auto& u : units) n += u.size();
    return n;
  }
};

RansStream build_rans(const Stream& s, const Decoded& d, const Symbols& y, bool side_in_rans) {
  RansStream r;
  r.side_in_rans = side_in_rans;
  if (!side_in_rans) {
    std::unique_ptr<Models> m(new Models());
    tdct::RangeEncoder rc(&r.side_information);
    tdct::EncodeIO io{rc};
    encode_side_information(io, *m, s, d);
    rc.finish();
  }
  using namespace tdct::rans;
  ContextTables tables(stream_contexts(s.h.channel_count));
  std::vector<std::vector<Token>> tokens(s.h.layer_count);
  std::vector<BitWriter> raw(s.h.layer_count);
  std::vector<uint32_t> active(size_t(s.h.channel_count) * s.blocks * s.h.vertex_count);
  std::vector<uint32_t> active_count(size_t(s.h.channel_count) * s.blocks);
  for (uint32_t j = 0; j < s.h.layer_count; ++j) {
    RansEncodeIO io{&tokens[j], &raw[j], &tables};
    if (j == 0 && side_in_rans) {
      io.context_offset = s.h.channel_count * kContextsPerChannel;
      std::vector<uint16_t> labels = d.labels;
      code_labels_tokens(io, s.h.cluster_count, s.h.vertex_count, labels.data());
      int32_t identity[12];
      tdct::identity_quantized(s.h.affine_step_log2, identity);
      std::vector<int32_t> affine = d.affine;
      code_affine_tokens(io, s.h.affine_predictor, s.h.cluster_count, s.h.coded_frames(), identity, affine.data());
      r.side_tokens = tokens[j].size();
      r.side_raw_bits = raw[j].bit_count();
    }
    if (j == 0)
      for (uint32_t ch = 0; ch < s.h.channel_count; ++ch)
        for (uint32_t b = 0; b < s.blocks; ++b) {
          io.context_offset = ch * kContextsPerChannel;
          std::vector<uint16_t> eob(s.eob_of(d.eob, ch, b), s.eob_of(d.eob, ch, b) + s.width);
          code_end_of_block_tokens(io, s.h.vertex_count, s.h.block_frames(b), eob.data());
        }
    const size_t before = tokens[j].size();
    if (j == 0)
      for (size_t k = 0; k < active_count.size(); ++k)
        active_count[k] = first_active_vertices(s.h.vertex_count, &active[k * s.h.vertex_count]);
    for (uint32_t band = s.h.layers[j].first_band; band < s.h.layer_end_band(j); ++band)
      for (uint32_t ch = 0; ch < s.h.channel_count; ++ch)
        for (uint32_t b = 0; b < s.blocks; ++b) {
          if (band >= d.coded[size_t(ch) * s.blocks + b]) continue;
          io.context_offset = ch * kContextsPerChannel;
          const size_t at = s.row_offset(ch, b, band);
          const uint16_t* eob = s.eob_of(d.eob, ch, b);
          uint32_t* list = &active[(size_t(ch) * s.blocks + b) * s.h.vertex_count];
          uint32_t& count = active_count[size_t(ch) * s.blocks + b];
          count = keep_active(eob, band, list, count);
          code_band_tokens(io, band, s.h.vertex_count, eob, list, count,
                           band ? &y.rows[at - s.width] : static_cast<const int32_t*>(nullptr),
                           const_cast<int32_t*>(&y.rows[at]), s.predicted(ch) ? &y.residual[at] : nullptr,
                           s.predicted(ch));
        }
    r.coefficient_tokens += tokens[j].size() - before;
    if (j == 0) r.eob_tokens = before - r.side_tokens;
    for (size_t t = before; t < tokens[j].size(); ++t) r.escapes += tokens[j][t].symbol >= kCoefficientLiterals;
    r.raw_bits += raw[j].bit_count();
  }
  tables.normalise();
  for (uint32_t j = 0; j < s.h.layer_count; ++j) {
    BitWriter bits;
    if (j == 0) {
      tables.write(bits);
      r.table_bits = bits.bit_count();
    }
    bits.append(raw[j]);
    r.units.push_back(make_unit(bits.bytes(), encode_tokens(tokens[j], tables)));
  }
  for (uint32_t a : tables.alphabet) r.present_tables += a != 0;
  return r;
}

// Slot tables of every context (the caller's scratch in a real integration: 1.3 KB a context).
struct RansTables {
  std::vector<tdct::rans::DecodeTable> storage;
  explicit RansTables(uint32_t contexts) : storage(contexts) {}
};

bool rans_decode(const Stream& s, const RansStream& r, RansTables& t, Decoded& d) {
  using namespace tdct::rans;
  const uint32_t contexts = stream_contexts(s.h.channel_count);
  for (uint32_t j = 0; j < s.h.layer_count; ++j) {
    UnitView unit;
    if (!parse_unit(r.units[j].data(), r.units[j].size(), unit)) return false;
    BitReader raw(unit.raw, unit.raw_size);
    if (j == 0 && !read_context_tables(raw, contexts, t.storage.data())) return false;
    RansDecodeIO io{t.storage.data(), Decoder(unit.words, unit.word_count), raw};
    if (j == 0 && r.side_in_rans) {
      new (d.models.get()) Models();  // as the binary paths (not used here)
      io.tables = t.storage.data() + s.h.channel_count * kContextsPerChannel;
      code_labels_tokens(io, s.h.cluster_count, s.h.vertex_count, d.labels.data());
      int32_t identity[12];
      tdct::identity_quantized(s.h.affine_step_log2, identity);
      if (!io.failed)
        code_affine_tokens(io, s.h.affine_predictor, s.h.cluster_count, s.h.coded_frames(), identity,
                           d.affine.data());
    }
    if (j == 0)
      for (uint32_t ch = 0; ch < s.h.channel_count && !io.failed; ++ch) {
        io.tables = t.storage.data() + ch * kContextsPerChannel;
        for (uint32_t b = 0; b < s.blocks && !io.failed; ++b) {
          code_end_of_block_tokens(io, s.h.vertex_count, s.h.block_frames(b), s.eob_of(d.eob, ch, b));
          update_coded(s, d, ch, b);
          d.active_count[size_t(ch) * s.blocks + b] = first_active_vertices(s.h.vertex_count, d.active_of(s, ch, b));
        }
      }
    for (uint32_t band = s.h.layers[j].first_band; band < s.h.layer_end_band(j) && !io.failed; ++band)
      for (uint32_t ch = 0; ch < s.h.channel_count; ++ch) {
        io.tables = t.storage.data() + ch * kContextsPerChannel;
        for (uint32_t b = 0; b < s.blocks; ++b) {
          if (band >= d.coded[size_t(ch) * s.blocks + b]) continue;
          // (No memset of the row, unlike the binary path: code_band_tokens writes every entry.)
          float* row = d.rows.data() + s.row_offset(ch, b, band);
          const uint16_t* eob = s.eob_of(d.eob, ch, b);
          uint32_t* list = d.active_of(s, ch, b);
          uint32_t& count = d.active_count[size_t(ch) * s.blocks + b];
          count = keep_active(eob, band, list, count);
          code_band_tokens(io, band, s.h.vertex_count, eob, list, count,
                           band ? row - s.width : static_cast<const float*>(nullptr), row,
                           static_cast<const int32_t*>(nullptr), s.predicted(ch));
        }
      }
    if (io.failed || !io.rans.finished_cleanly() || io.raw_bits.overrun()) return false;
  }
  return true;
}

bool side_information_decode(const Stream& s, const RansStream& r, Decoded& d) {
  new (d.models.get()) Models();
  tdct::RangeDecoder rc(r.side_information.data(), r.side_information.size());
  tdct::DecodeIO io{rc};
  decode_side_information(io, s, d);
  return !io.failed && !rc.overrun();
}

// ---- One input ---------------------------------------------------------------------------------------------

struct Result {
  std::string name, failure;
  uint32_t V = 0, F = 0, clusters = 0, block_length = 0, layers = 0;
  uint64_t stream_bytes = 0, header_bytes = 0, binary_entropy_bytes = 0;
  RansStream split, all;  // split: side information binary in its own unit; all: everything as rANS tokens
  double binary_ms = 0, binary_side_ms = 0, split_ms = 0, split_side_ms = 0, all_ms = 0;
  double decode_ms = 0;  // today's whole tdct_decode_parallel (1 job, small scratch), for scale
};

// The rANS decode must give exactly the binary decode's data.
std::string compare(const Stream& s, const Decoded& binary, const Decoded& rans) {
  if (rans.eob != binary.eob) return "other end-of-block counts";
  if (rans.labels != binary.labels || rans.affine != binary.affine) return "other side information";
  // Rows past a block's coded bands are neither written nor read by either decoder: compare the coded ones.
  for (uint32_t ch = 0; ch < s.h.channel_count; ++ch)
    for (uint32_t b = 0; b < s.blocks; ++b)
      for (uint32_t band = 0; band < binary.coded[size_t(ch) * s.blocks + b]; ++band) {
        const size_t off = s.row_offset(ch, b, band);
        if (std::memcmp(&rans.rows[off], &binary.rows[off], s.width * sizeof(float)) != 0) return "other rows";
      }
  return "";
}

Result run(const std::string& name, const tdct::MeshSequence& sequence, const Options& o) {
  Result res;
  res.name = name;
  res.V = sequence.vertex_count;
  res.F = sequence.frame_count;
  tdct::EncoderInput input;
  input.positions = &sequence;
  // One vertex range: the binary paths below follow a one-range 2.0 stream (layer-0 substream = maps, labels, end
  // of block, bands); the rANS units are compared against it, contexts and all.
  tdct::EncoderParams params = tdct::default_preset();
  params.max_ranges = 1;
  params.transform = tdct::Transform::Dct;  // the 2.0 syntax the prototype re-codes (no coded basis)
  tdct::EncodeResult encoded = tdct::encode(input, params);
  res.clusters = encoded.stats.clusters;
  res.block_length = encoded.stats.block_length;
  Stream s;
  if (tdct::parse_header(encoded.stream.data(), encoded.stream.size(), s.h) != TDCT_OK) {
    res.failure = "cannot parse the stream header";
    return res;
  }
  if (s.h.range_count != 1) {
    res.failure = "the bench reads one-range streams only";
    return res;
  }
  s.width = size_t(s.h.vertex_count) * 3;
  s.blocks = s.h.block_count();
  res.layers = s.h.layer_count;
  res.stream_bytes = encoded.stream.size();
  res.header_bytes = s.h.payload_offset();
  const uint8_t* at = encoded.stream.data() + s.h.payload_offset();
  for (uint32_t j = 0; j < s.h.layer_count; ++j) {
    s.layer_data.push_back(at);
    s.layer_size.push_back(uint32_t(s.h.layers[j].byte_size));  // one substream: a u32 record
    at += s.h.layers[j].byte_size;
    res.binary_entropy_bytes += s.h.layers[j].byte_size;
  }

  Decoded binary(s), split(s), all(s);
  if (!binary_decode(s, binary, false)) {
    res.failure = "binary decode failed";
    return res;
  }
  const Symbols symbols = symbols_of(s, binary);
  if (!binary_reencode_matches(s, binary, symbols)) {
    res.failure = "the decoded symbols do not re-encode to the stream's layers";
    return res;
  }
  res.split = build_rans(s, binary, symbols, false);
  res.all = build_rans(s, binary, symbols, true);
  const uint32_t contexts = tdct::rans::stream_contexts(s.h.channel_count);
  RansTables split_tables(contexts), all_tables(contexts);
  if (!rans_decode(s, res.split, split_tables, split) || !side_information_decode(s, res.split, split)) {
    res.failure = "rANS (side information binary) decode failed";
    return res;
  }
  if (!rans_decode(s, res.all, all_tables, all)) {
    res.failure = "rANS decode failed";
    return res;
  }
  for (const Decoded* d : {&split, &all}) {
    const std::string difference = compare(s, binary, *d);
    if (!difference.empty()) {
      res.failure = "rANS decode differs from the binary one: " + difference;
      return res;
    }
  }

  // Today's whole decode (entropy + reconstruction), as tdct_bench_decode_vs_meshopt's 1-thread row: all F frames
  // into float positions, one job, the small scratch.
  std::vector<float> positions(size_t(res.V) * res.F * 3);
  tdct_channel_buffers io = {};
  io.base = sequence.frame(0);
  io.output = positions.data();
  io.output_size = positions.size() * sizeof(float);
  uint64_t small_scratch = 0;
  if (tdct_decode_scratch_size(encoded.stream.data(), encoded.stream.size(), nullptr, &io, 1, 1, &small_scratch) !=
      TDCT_OK) {
    res.failure = "tdct_decode_scratch_size failed";
    return res;
  }
  std::vector<uint8_t> scratch(static_cast<size_t>(small_scratch));
  const tdct_parallel_options serial = {1, nullptr, nullptr};
  auto decode_whole = [&] {
    return tdct_decode_parallel(encoded.stream.data(), encoded.stream.size(), nullptr, &io, 1, scratch.data(),
                                scratch.size(), &serial) == TDCT_OK;
  };
  if (!decode_whole() || positions != encoded.decoded[0]) {
    res.failure = "tdct_decode_parallel does not give the encoder's reconstruction";
    return res;
  }

  std::vector<double> binary_ms, binary_side_ms, split_ms, split_side_ms, all_ms, decode_ms;
  // CPU time of this thread: the machine is shared, and time spent descheduled is not the decoder's.
  auto thread_ms = [] {
    timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
  };
  auto time_ms = [&](auto&& f) {
    const double t0 = thread_ms();
    const bool ok = f();
    const double ms = thread_ms() - t0;
    return ok ? ms : -1.0;
  };
  for (int k = 0; k < o.runs; ++k) {
    binary_ms.push_back(time_ms([&] { return binary_decode(s, binary, false); }));
    all_ms.push_back(time_ms([&] { return rans_decode(s, res.all, all_tables, all); }));
    binary_side_ms.push_back(time_ms([&] { return binary_decode(s, binary, true); }));
    split_ms.push_back(time_ms([&] { return rans_decode(s, res.split, split_tables, split); }));
    split_side_ms.push_back(time_ms([&] { return side_information_decode(s, res.split, split); }));
    decode_ms.push_back(time_ms(decode_whole));
  }
  for (const auto* v : {&binary_ms, &binary_side_ms, &split_ms, &split_side_ms, &all_ms, &decode_ms})
    if (*std::min_element(v->begin(), v->end()) < 0) res.failure = "a timed decode failed";
  res.binary_ms = median(binary_ms);
  res.binary_side_ms = median(binary_side_ms);
  res.split_ms = median(split_ms);
  res.split_side_ms = median(split_side_ms);
  res.all_ms = median(all_ms);
  res.decode_ms = median(decode_ms);
  return res;
}

void report(Report& rep, const std::vector<Result>& results) {
  rep.line("Sizes (bytes). Binary = today's stream: its layers; side info = labels + affine maps coded alone by the "
           "binary coder (measured by re-encoding them). rANS split = that binary side info unit + rANS units of end "
           "of block and coefficients; rANS all = rANS units of everything (labels, maps, end of block, "
           "coefficients). Every rANS size includes its tables (once, in layer 0), the 4-byte raw size of each "
           "layer unit and the 12 bytes of final states per layer. Ratios are of whole streams (header + layers).");
  rep.line();
  rep.line("| sequence | V x F | K, block, layers | binary layers | of which side info (alone) | rANS split | "
           "ratio | rANS all | of which tables (contexts) | ratio |");
  rep.line("|---|---|---|---:|---:|---:|---:|---:|---:|---:|");
  for (const Result& r : results) {
    if (!r.failure.empty()) {
      rep.line("| " + r.name + " | FAILED: " + r.failure + " |");
      continue;
    }
    rep.line(format_string("| %s | %u x %u | %u, %u, %u | %llu | %zu | %llu | %.4f | %llu | %.0f (%llu) | %.4f |",
                           r.name.c_str(), r.V, r.F, r.clusters, r.block_length, r.layers,
                           static_cast<unsigned long long>(r.binary_entropy_bytes), r.split.side_information.size(),
                           static_cast<unsigned long long>(r.split.bytes()),
                           double(r.header_bytes + r.split.bytes()) / double(r.stream_bytes),
                           static_cast<unsigned long long>(r.all.bytes()), double(r.all.table_bits) / 8,
                           static_cast<unsigned long long>(r.all.present_tables),
                           double(r.header_bytes + r.all.bytes()) / double(r.stream_bytes)));
  }
  rep.line();
  rep.line("Decode time (ms, median of the runs, CPU time of the thread) and rates, one thread. MB/s = coded bytes of "
           "that part / its time; M tok/s = tokens (rANS symbols; for binary the same count of coded values) / time; "
           "Mvf/s = V x F / time. Binary coefficient part = whole - side info (the layer-0 prefix decoded alone). "
           "Today's whole decode = tdct_decode_parallel with one job and the small scratch (entropy + "
           "reconstruction, as tdct_bench_decode_vs_meshopt's 1-thread row), timed in the same runs; the estimate "
           "replaces its entropy part by the rANS one: whole - binary whole + rANS all.");
  rep.line();
  rep.line("| sequence | binary whole | binary side info | binary coeff. part: MB/s, M coeff/s | rANS split: units + "
           "side info (binary) | rANS units: MB/s, M coeff/s | rANS all | rANS all: MB/s, M tok/s | binary Mvf/s | "
           "rANS all Mvf/s | speed-up (all; split) | today's whole tdct_decode, 1 job: ms, Mvf/s | the same with rANS "
           "all instead (estimate): ms, Mvf/s |");
  rep.line("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
  for (const Result& r : results) {
    if (!r.failure.empty()) continue;
    const double binary_coefficient_ms = r.binary_ms - r.binary_side_ms;
    const double binary_coefficient_bytes = double(r.binary_entropy_bytes) - double(r.split.side_information.size());
    const double coefficient_tokens = double(r.split.coefficient_tokens + r.split.eob_tokens);
    const double units = double(r.split.bytes() - r.split.side_information.size());
    const double all_tokens = double(r.all.coefficient_tokens + r.all.eob_tokens + r.all.side_tokens);
    const double vf = double(r.V) * r.F;
    rep.line(format_string(
        "| %s | %.3f | %.3f | %.1f, %.1f | %.3f + %.3f | %.1f, %.1f | %.3f | %.1f, %.1f | %.1f | %.1f | %.2fx; "
        "%.2fx | %.3f, %.1f | %.3f, %.1f |",
        r.name.c_str(), r.binary_ms, r.binary_side_ms, binary_coefficient_bytes / 1e3 / binary_coefficient_ms,
        coefficient_tokens / 1e3 / binary_coefficient_ms, r.split_ms, r.split_side_ms, units / 1e3 / r.split_ms,
        coefficient_tokens / 1e3 / r.split_ms, r.all_ms, double(r.all.bytes()) / 1e3 / r.all_ms,
        all_tokens / 1e3 / r.all_ms, vf / 1e3 / r.binary_ms, vf / 1e3 / r.all_ms, r.binary_ms / r.all_ms,
        r.binary_ms / (r.split_ms + r.split_side_ms), r.decode_ms, vf / 1e3 / r.decode_ms,
        r.decode_ms - r.binary_ms + r.all_ms, vf / 1e3 / (r.decode_ms - r.binary_ms + r.all_ms)));
  }
  rep.line();
  for (const Result& r : results) {
    if (!r.failure.empty()) continue;
    rep.line(format_string(
        "- %s: tokens: end of block %llu, coefficients %llu (escapes %llu), labels + maps %llu; raw bits (signs, "
        "escape suffixes, label bits; tables not included) %llu B, of which labels + maps %llu B.",
        r.name.c_str(), static_cast<unsigned long long>(r.all.eob_tokens),
        static_cast<unsigned long long>(r.all.coefficient_tokens), static_cast<unsigned long long>(r.all.escapes),
        static_cast<unsigned long long>(r.all.side_tokens), static_cast<unsigned long long>(r.all.raw_bits / 8),
        static_cast<unsigned long long>(r.all.side_raw_bits / 8)));
  }
}
}  // namespace

int main(int argc, char** argv) {
  const Options o = parse_options(argc, argv);
  Report rep;
  rep.line("# Entropy layer prototype: adaptive binary range coder vs static-table rANS (tdct_bench_entropy)");
  rep.line();
  rep.line(format_string("Machine: %u hardware threads, CPU %s, load average at start %s. One thread.",
                         std::thread::hardware_concurrency(), cpu_model().c_str(), load_average().c_str()));
  rep.line();

  std::vector<std::pair<std::string, tdct::MeshSequence>> inputs;
  tdct::testgen::GeneratorOptions g;
  g.kind = tdct::testgen::Kind::ArticulatedLimbs;
  g.target_vertices = o.vertices;
  g.frames = o.frames;
  inputs.emplace_back(format_string("generated %s%s", tdct::testgen::kind_name(g.kind),
                                    o.quick ? " (--quick size)" : " (Dance size)"),
                      tdct::testgen::generate(g));
  if (!o.quick)
    for (const char* file : {"cow.glb", "horse-gallop.glb"}) {
      const std::filesystem::path path = std::filesystem::path(o.corpus_dir) / "classic" / file;
      if (!std::filesystem::exists(path)) {
        rep.line(std::string("skipping ") + file + ": not found at " + path.string());
        continue;
      }
      try {
        inputs.emplace_back(file, tdct::gltf::read_morph_sequence(tdct::gltf::load(path.string()), 0, 0));
      } catch (const std::exception& e) {
        std::fprintf(stderr, "cannot read %s: %s\n", path.c_str(), e.what());
        return 2;
      }
    }

  std::vector<Result> results;
  for (const auto& [name, sequence] : inputs) {
    std::fprintf(stderr, "%s ...\n", name.c_str());
    results.push_back(run(name, sequence, o));
  }
  report(rep, results);
  rep.line();
  rep.line(format_string("Load average at the end: %s.", load_average().c_str()));
  if (!o.out_path.empty()) {
    std::ofstream out(o.out_path);
    out << rep.text();
  }
  for (const Result& r : results)
    if (!r.failure.empty()) {
      std::fprintf(stderr, "%s: %s\n", r.name.c_str(), r.failure.c_str());
      return 1;
    }
  return 0;
}
