/* A C program that uses only the installed gltf_tdct_decoder package: decodes the golden v1.0 stream and
 * compares every frame with the frozen output bit for bit.
 * Usage: consumer STREAM.tdct EXPECTED.f32 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <tdct_decoder.h>

/* Frame 0 of the golden sequence (tests/codec/test_stream_safety.cpp, golden_sequence()): a 6 x 6 grid in the
 * z = 0 plane, vertex y * 6 + x at (x / 5, y / 5, 0). */
enum { kGridSide = 6 };

static void* read_file(const char* path, size_t* size) {
  FILE* f = fopen(path, "rb");
  if (!f) return NULL;
  void* data = NULL;
  long n = -1;
  if (fseek(f, 0, SEEK_END) == 0 && (n = ftell(f)) >= 0 && fseek(f, 0, SEEK_SET) == 0) {
    data = malloc(n ? (size_t)n : 1);
    if (data && fread(data, 1, (size_t)n, f) != (size_t)n) {
      free(data);
      data = NULL;
    }
  }
  fclose(f);
  *size = (size_t)n;
  return data;
}

/* A job runner as an engine would write one over its thread pool; here the jobs run backwards on this thread
 * (their order must not matter). */
static void run_jobs_backwards(void* user, tdct_job_function job, void* job_context, uint32_t job_count) {
  ++*(int*)user;
  while (job_count-- > 0) job(job_context, job_count);
}

static int fail(const char* what, int result) {
  fprintf(stderr, "consumer: %s: %s (%d)\n", what, tdct_result_string(result), result);
  return 1;
}

int main(int argc, char** argv) {
  if (argc != 3) {
    fprintf(stderr, "usage: %s STREAM.tdct EXPECTED.f32\n", argv[0]);
    return 2;
  }
  size_t stream_size = 0, expected_size = 0;
  unsigned char* stream = read_file(argv[1], &stream_size);
  float* expected = read_file(argv[2], &expected_size);
  if (!stream || !expected) {
    fprintf(stderr, "consumer: cannot read %s\n", stream ? argv[2] : argv[1]);
    return 2;
  }

  tdct_stream_info info;
  int r = tdct_read_info(stream, stream_size, &info);
  if (r != TDCT_OK) return fail("tdct_read_info", r);
  if (info.vertex_count != kGridSide * kGridSide || info.channel_count != 1 ||
      info.layers_available != info.layer_count) {
    fprintf(stderr, "consumer: unexpected stream: %u vertices, %u channels, %u/%u layers\n", info.vertex_count,
            info.channel_count, info.layers_available, info.layer_count);
    return 1;
  }

  float base[kGridSide * kGridSide * 3];
  for (int y = 0; y < kGridSide; ++y)
    for (int x = 0; x < kGridSide; ++x) {
      float* p = base + 3 * (y * kGridSide + x);
      p[0] = (float)x / 5.0f;
      p[1] = (float)y / 5.0f;
      p[2] = 0.0f;
    }

  const size_t output_size = (size_t)info.vertex_count * info.frame_count * 3 * sizeof(float);
  float* output = malloc(output_size);
  void* scratch = malloc(info.scratch_size ? (size_t)info.scratch_size : 1);
  if (!output || !scratch) return 2;
  tdct_channel_buffers channel;
  memset(&channel, 0, sizeof channel);
  channel.base = base;
  channel.output = output;
  channel.output_size = output_size;
  r = tdct_decode(stream, stream_size, NULL, &channel, 1, scratch, (size_t)info.scratch_size);
  if (r != TDCT_OK) return fail("tdct_decode", r);

  if (expected_size != output_size || memcmp(expected, output, output_size) != 0) {
    fprintf(stderr, "consumer: decoded frames differ from %s (%zu vs %zu bytes)\n", argv[2], output_size,
            expected_size);
    return 1;
  }

  /* The small scratch (coefficients kept in the output) and the reconstruction split into jobs. */
  uint64_t small_size = 0;
  r = tdct_decode_scratch_size(stream, stream_size, NULL, &channel, 1, 3, &small_size);
  if (r != TDCT_OK) return fail("tdct_decode_scratch_size", r);
  void* small = malloc((size_t)small_size);
  if (!small) return 2;
  memset(output, 0, output_size);
  int runs = 0;
  tdct_parallel_options parallel;
  memset(&parallel, 0, sizeof parallel);
  parallel.job_count = 3;
  parallel.run_jobs = run_jobs_backwards;
  parallel.user = &runs;
  r = tdct_decode_parallel(stream, stream_size, NULL, &channel, 1, small, (size_t)small_size, &parallel);
  if (r != TDCT_OK) return fail("tdct_decode_parallel", r);
  if (runs != 1 || memcmp(expected, output, output_size) != 0) {
    fprintf(stderr, "consumer: tdct_decode_parallel with %llu scratch bytes differs from %s\n",
            (unsigned long long)small_size, argv[2]);
    return 1;
  }
  printf("consumer: %u vertices x %u frames decoded bit-exactly (%zu stream bytes, %llu scratch bytes; %llu with "
         "the coefficients in the output, 3 jobs)\n",
         info.vertex_count, info.frame_count, stream_size, (unsigned long long)info.scratch_size,
         (unsigned long long)small_size);
  free(small);
  free(scratch);
  free(output);
  free(expected);
  free(stream);
  return 0;
}
