// libFuzzer target: arbitrary bytes through tdct_read_tracks_info + tdct_read_track_infos + tdct_decode_tracks
// (decode_tracks() in stream_fuzz_decode.h), as given and again with the payload CRC made valid, so that the
// fuzzer also explores the descriptor and track syntax behind it. Seeds: corpus/tracks (the golden track stream
// and encoder output written by make_track_corpus).
#include <cstddef>
#include <cstdint>

#include "stream_fuzz_decode.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  tdct_fuzz::decode_tracks(data, size);
  std::vector<uint8_t> fixed = tdct_fuzz::with_valid_track_crc(data, size);
  if (!fixed.empty()) tdct_fuzz::decode_tracks(fixed.data(), fixed.size());
  return 0;
}
