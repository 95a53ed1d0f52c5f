/* The struct layouts tdct_decoder.js reads and writes in wasm32 memory: a change to tdct_decoder.h that moves a
 * field fails the wasm build here instead of corrupting memory at run time. No code. */
#include <stddef.h>

#include "tdct_decoder.h"

_Static_assert(sizeof(void*) == 4 && sizeof(size_t) == 4, "wasm32");
_Static_assert(offsetof(tdct_stream_info, vertex_count) == 8, "tdct_stream_info");
_Static_assert(offsetof(tdct_stream_info, channel_type) == 28, "tdct_stream_info");
_Static_assert(offsetof(tdct_stream_info, channel_step) == 40, "tdct_stream_info");
_Static_assert(offsetof(tdct_stream_info, layer_count) == 52, "tdct_stream_info");
_Static_assert(offsetof(tdct_stream_info, layer_end_band) == 60, "tdct_stream_info");
_Static_assert(offsetof(tdct_stream_info, layer_end_offset) == 320, "tdct_stream_info");
_Static_assert(offsetof(tdct_stream_info, scratch_size) == 832, "tdct_stream_info");
_Static_assert(sizeof(tdct_stream_info) == 840, "tdct_stream_info");
_Static_assert(offsetof(tdct_channel_buffers, output) == 8, "tdct_channel_buffers");
_Static_assert(offsetof(tdct_channel_buffers, output_frame_stride) == 20, "tdct_channel_buffers");
_Static_assert(sizeof(tdct_channel_buffers) == 24, "tdct_channel_buffers");
_Static_assert(offsetof(tdct_decode_options, vertex_count) == 16, "tdct_decode_options");
_Static_assert(sizeof(tdct_decode_options) == 20, "tdct_decode_options");
_Static_assert(sizeof(tdct_parallel_options) == 12, "tdct_parallel_options");
/* Keyed-track streams: the 64-bit fields are 8-aligned, so padding follows track_count and step. */
_Static_assert(offsetof(tdct_tracks_info, track_count) == 8, "tdct_tracks_info");
_Static_assert(offsetof(tdct_tracks_info, stream_size) == 16, "tdct_tracks_info");
_Static_assert(offsetof(tdct_tracks_info, value_count) == 24, "tdct_tracks_info");
_Static_assert(offsetof(tdct_tracks_info, scratch_size) == 32, "tdct_tracks_info");
_Static_assert(sizeof(tdct_tracks_info) == 40, "tdct_tracks_info");
_Static_assert(offsetof(tdct_track_info, kind) == 0, "tdct_track_info");
_Static_assert(offsetof(tdct_track_info, coding) == 4, "tdct_track_info");
_Static_assert(offsetof(tdct_track_info, groups) == 8, "tdct_track_info");
_Static_assert(offsetof(tdct_track_info, component_count) == 12, "tdct_track_info");
_Static_assert(offsetof(tdct_track_info, block_length) == 16, "tdct_track_info");
_Static_assert(offsetof(tdct_track_info, key_count) == 20, "tdct_track_info");
_Static_assert(offsetof(tdct_track_info, step) == 24, "tdct_track_info");
_Static_assert(offsetof(tdct_track_info, value_count) == 32, "tdct_track_info");
_Static_assert(sizeof(tdct_track_info) == 40, "tdct_track_info");
