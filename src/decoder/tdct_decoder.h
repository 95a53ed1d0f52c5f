/*
 * gltf-tdct runtime decoder: decodes a TDCT motion stream (the payload of the EXT_tdct_compression glTF
 * extension) into per-frame vertex attributes.
 *
 * - C API, no dependencies beyond the C/C++ standard library, no global state, no allocation: the caller
 *   owns every buffer. tdct_read_info() says how much scratch memory tdct_decode() needs.
 * - Safe for untrusted input: every entry point takes the stream size and the output sizes, validates the
 *   header against fixed limits before touching any buffer, and never reads or writes out of bounds, whatever
 *   the bytes. Each layer (2.0: each substream) carries a CRC-32; a complete one that fails it is reported as
 *   corrupt.
 * - Progressive: the stream is a sequence of layers ordered from low to high temporal frequency. A prefix of
 *   the stream decodes the complete layers it holds (at least layer 0) into a coarser animation. A 2.0 layer is
 *   complete when all of its vertex ranges' substreams are.
 * - Levels of detail: with vertex_count at a range boundary of a 2.0 stream, only the substreams of the ranges
 *   below it are decoded (and the other ranges' layer-0 affine map shares).
 * - Deterministic: the output is bit-identical on every conforming platform (IEEE-754 binary32, no fused
 *   multiply-add contraction; see the spec's "Arithmetic" section).
 */
#ifndef TDCT_DECODER_H
#define TDCT_DECODER_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define TDCT_MAX_CHANNELS 3
#define TDCT_MAX_LAYERS 64

enum tdct_result {
  TDCT_OK = 0,
  TDCT_ERROR_INVALID_ARGUMENT = -1, /* a null pointer, a bad option, a channel count mismatch */
  TDCT_ERROR_TRUNCATED = -2,        /* the stream ends before the header or before layer 0 is complete */
  TDCT_ERROR_CORRUPT = -3,          /* header field out of range, CRC mismatch, or invalid coded data */
  TDCT_ERROR_UNSUPPORTED = -4,      /* not a TDCT stream of a version or type this decoder knows */
  TDCT_ERROR_BUFFER_TOO_SMALL = -5, /* an output or scratch buffer is smaller than needed */
  TDCT_ERROR_LIMITS = -6            /* the stream is valid but exceeds this decoder's size limits */
};

enum tdct_channel_type { TDCT_CHANNEL_POSITION = 0, TDCT_CHANNEL_NORMAL = 1, TDCT_CHANNEL_TANGENT = 2 };

typedef struct tdct_stream_info {
  uint32_t version_major;
  uint32_t version_minor;
  uint32_t vertex_count;
  uint32_t frame_count; /* including frame 0, the base the caller supplies */
  uint32_t block_length;
  uint32_t cluster_count;
  uint32_t channel_count;
  uint32_t channel_type[TDCT_MAX_CHANNELS];
  float channel_step[TDCT_MAX_CHANNELS];
  uint32_t layer_count;
  uint32_t layers_available; /* complete layers inside the bytes given (0 if layer 0 is incomplete) */
  uint32_t layer_end_band[TDCT_MAX_LAYERS];
  uint64_t layer_end_offset[TDCT_MAX_LAYERS]; /* stream bytes needed to hold layers 0..j */
  uint64_t scratch_size;                      /* bytes of scratch memory tdct_decode() needs */
} tdct_stream_info;

/* Parses and validates the header. Works on any prefix that holds the header. */
int tdct_read_info(const void* stream, size_t stream_size, tdct_stream_info* info);

typedef struct tdct_channel_buffers {
  const float* base;           /* frame-0 values, vertex_count x 3 floats */
  size_t base_stride;          /* bytes between vertices; 0 means 12 */
  float* output;               /* receives the requested frames */
  size_t output_size;          /* bytes available at output */
  size_t output_vertex_stride; /* bytes between vertices; 0 means 12 */
  size_t output_frame_stride;  /* bytes between frames; 0 means vertex_count * vertex stride */
} tdct_channel_buffers;

typedef struct tdct_decode_options {
  uint32_t first_frame;   /* first frame written (frame 0 is the base itself) */
  uint32_t frame_count;   /* frames written; 0 means all frames from first_frame */
  uint32_t max_layers;    /* decode at most this many layers; 0 means every complete layer */
  uint32_t output_deltas; /* nonzero: write value - base, i.e. morph target displacements */
  uint32_t vertex_count;  /* reconstruct only vertices [0, vertex_count); 0 means all. With vertices ordered
                             coarse to fine this is a level of detail: only its spectra are inverse-transformed */
} tdct_decode_options;

/* Decodes frames [first_frame, first_frame + frame_count) of every channel (of the first vertex_count vertices;
 * base and output buffers then hold that many vertices and the default frame stride uses that count). channels[i] describes stream
 * channel i; channel_count must equal the stream's. options may be NULL (all frames, all layers, values). */
int tdct_decode(const void* stream, size_t stream_size, const tdct_decode_options* options,
                const tdct_channel_buffers* channels, uint32_t channel_count, void* scratch,
                size_t scratch_size);

const char* tdct_result_string(int result);

/* ---- Multi-threaded decoding and the small-scratch (in-place) decode ---------------------------------------
 *
 * A format 2.0 stream splits its vertices into ranges whose substreams are coded independently: their entropy
 * decoding splits into jobs (the ranges spread over them), and so does reconstruction -- the prediction and the
 * inverse DCT of every vertex chunk. In a 1.0 stream every layer's contexts continue the previous layer's, so
 * its entropy decoding is serial and only reconstruction is split. The library starts no threads: the caller
 * runs the jobs, e.g. on its own thread pool. Every job count and every scratch layout gives output
 * bit-identical to tdct_decode().
 *
 * Scratch: tdct_decode() and tdct_decode_parallel() accept either
 *  - at least tdct_stream_info.scratch_size (plus TDCT_JOB_SCRATCH_BYTES(block_length) per job beyond the first):
 *    the decoded coefficients are kept in the scratch and the output is written only by a successful decode; or
 *  - less, down to what tdct_decode_scratch_size() returns for that call: when the call decodes every coded frame
 *    of every vertex into outputs with a 12-byte vertex stride that overlap neither each other nor the bases, the
 *    coefficients are kept in the output buffers themselves and scratch is O(V) (side information, end-of-block
 *    counts, the DCT basis, one vertex chunk per job). On a failed decode the output contents are then
 *    unspecified. */

/* Runs job(job_context, i) for every i in [0, job_count), in any order, on any threads, and returns when all of
 * them have finished. The jobs write disjoint memory and call nothing back. */
typedef void (*tdct_job_function)(void* job_context, uint32_t job_index);
typedef void (*tdct_run_jobs_function)(void* user, tdct_job_function job, void* job_context, uint32_t job_count);

typedef struct tdct_parallel_options {
  uint32_t job_count;              /* jobs the decode is split into; 0 or 1: one */
  tdct_run_jobs_function run_jobs; /* NULL: the decoder runs the jobs itself, one after another */
  void* user;                      /* passed to run_jobs */
} tdct_parallel_options;

/* At least the bytes of scratch each job needs (a group of vertex chunks' spectra) for streams of this block
 * length; tdct_decode_scratch_size() gives the exact total. */
#define TDCT_JOB_SCRATCH_BYTES(block_length) ((uint64_t)(block_length) * 512u + 131072u)

/* The smallest scratch that tdct_decode_parallel() with these arguments (and job_count jobs; 0 means 1) needs,
 * in *scratch_size. The same validation as the decode, without decoding. */
int tdct_decode_scratch_size(const void* stream, size_t stream_size, const tdct_decode_options* options,
                             const tdct_channel_buffers* channels, uint32_t channel_count, uint32_t job_count,
                             uint64_t* scratch_size);

/* tdct_decode() split into parallel->job_count jobs run by parallel->run_jobs: a 2.0 stream's entropy decoding
 * (one run_jobs call, at most one job per vertex range) and the reconstruction (a second call). parallel may be
 * NULL (one job). */
int tdct_decode_parallel(const void* stream, size_t stream_size, const tdct_decode_options* options,
                         const tdct_channel_buffers* channels, uint32_t channel_count, void* scratch,
                         size_t scratch_size, const tdct_parallel_options* parallel);

/* ---- Keyed animation tracks (stream_type 1) ------------------------------------------------------------------
 * A keyed-track stream holds animation sampler data: key times (sampler inputs) and key values (sampler outputs:
 * translation, rotation, scale, weights; CUBICSPLINE outputs with their tangents), each track decoding to the
 * float32 array of the glTF accessor it replaces (element-major, tightly packed). Tracks are not progressive:
 * the whole stream is needed, and it carries one CRC-32. */

#define TDCT_STREAM_MESH_MOTION 0
#define TDCT_STREAM_KEYED_TRACKS 1

enum tdct_track_kind { TDCT_TRACK_TIMES = 0, TDCT_TRACK_VALUES = 1, TDCT_TRACK_QUATERNIONS = 2 };

/* The stream type (TDCT_STREAM_*) of a stream of a version this decoder knows, or a negative tdct_result. */
int tdct_stream_type(const void* stream, size_t stream_size);

typedef struct tdct_tracks_info {
  uint32_t version_major;
  uint32_t version_minor;
  uint32_t track_count;
  uint64_t stream_size;  /* bytes of the whole stream (header and payload) */
  uint64_t value_count;  /* floats all tracks decode to */
  uint64_t scratch_size; /* bytes of scratch memory tdct_decode_tracks() needs */
} tdct_tracks_info;

typedef struct tdct_track_info {
  uint32_t kind;            /* tdct_track_kind */
  uint32_t coding;          /* see the spec: times uniform/delta/raw; values constant/DCT */
  uint32_t groups;          /* 1, or 3 for a CUBICSPLINE output (in-tangent, value, out-tangent per key) */
  uint32_t component_count; /* floats per element: 1 for times, 4 for rotations, 3, or the morph target count */
  uint32_t block_length;
  uint32_t key_count;
  float step;           /* quantisation step of a DCT-coded track, else 0 */
  uint64_t value_count; /* floats the track decodes to: key_count * groups * component_count */
} tdct_track_info;

/* Parses and validates the header and the track descriptors (at the start of the payload). */
int tdct_read_tracks_info(const void* stream, size_t stream_size, tdct_tracks_info* info);
/* Describes every track: infos has room for count = track_count entries. */
int tdct_read_track_infos(const void* stream, size_t stream_size, tdct_track_info* infos, uint32_t count);

/* Decodes every track: outputs[i] receives track i's value_count floats (output_sizes[i] bytes available).
 * track_count must equal the stream's. Key times are checked to increase strictly, values to be finite. */
int tdct_decode_tracks(const void* stream, size_t stream_size, float* const* outputs, const size_t* output_sizes,
                       uint32_t track_count, void* scratch, size_t scratch_size);

#ifdef __cplusplus
}
#endif

#endif /* TDCT_DECODER_H */
