// libFuzzer target: arbitrary bytes through tdct_read_info + tdct_decode (see stream_fuzz_decode.h), as given
// and again with the layer CRCs made valid, so that the fuzzer also explores the coded data behind them. A
// mutation that makes the stream type byte say "keyed tracks" goes to the track decoder, as in a loader
// (decode_any); fuzz_track_decoder explores that decoder from its own seeds.
#include <cstddef>
#include <cstdint>

#include "stream_fuzz_decode.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  tdct_fuzz::decode_any(data, size);
  std::vector<uint8_t> fixed = tdct_fuzz::with_valid_crcs(data, size);
  if (!fixed.empty()) tdct_fuzz::decode_stream(fixed.data(), fixed.size());
  return 0;
}
