// Pieces every benchmark program shares: report text, machine description, medians and the METRICS.md
// distortion measures. Header-only; each program includes it once.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include "common/mesh_sequence.h"

namespace tdct_bench {

inline std::string format_string(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
inline std::string format_string(const char* fmt, ...) {
  char buffer[2048];
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(buffer, sizeof buffer, fmt, args);
  va_end(args);
  return buffer;
}

// A bench's command line, read word by word: next() moves to the next word, flag() is that word, value() the word
// after it (and moves on to it), count() that word as a whole number in [1, 1000000]. A missing or malformed value
// calls `usage(2)`, the program's usage function, which prints the usage and exits (it must not return).
class Arguments {
 public:
  Arguments(int argc, char** argv, void (*usage)(int status)) : argc_(argc), argv_(argv), usage_(usage) {}
  bool next() { return ++i_ < argc_; }
  std::string flag() const { return argv_[i_]; }
  const char* value() {
    if (i_ + 1 >= argc_) usage_(2);
    return argv_[++i_];
  }
  uint32_t count() {
    const char* text = value();
    char* end = nullptr;
    const long v = std::strtol(text, &end, 10);
    if (end == text || *end || v <= 0 || v > 1000000) usage_(2);
    return uint32_t(v);
  }

 private:
  int argc_;
  char** argv_;
  void (*usage_)(int status);
  int i_ = 0;
};

// Lines printed as they come and kept for the results file.
class Report {
 public:
  void line(const std::string& text = "") {
    std::cout << text << '\n' << std::flush;
    text_ += text;
    text_ += '\n';
  }
  const std::string& text() const { return text_; }

 private:
  std::string text_;
};

inline std::string cpu_model() {
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpuinfo, line))
    if (line.rfind("model name", 0) == 0) {
      const size_t colon = line.find(':');
      if (colon != std::string::npos) return line.substr(line.find_first_not_of(' ', colon + 1));
    }
  return "unknown";
}

// Other work on the machine slows the timings (not the rates or errors); the load average says how much.
inline std::string load_average() {
  std::ifstream loadavg("/proc/loadavg");
  std::string one, five, fifteen;
  loadavg >> one >> five >> fifteen;
  return loadavg ? one + " " + five + " " + fifteen : "unknown";
}

inline double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

inline double bbox_diagonal(const float* xyz, uint32_t vertex_count) {
  double lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::numeric_limits<double>::infinity();
    hi[a] = -lo[a];
  }
  for (uint32_t v = 0; v < vertex_count; ++v)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], double(xyz[v * 3 + a]));
      hi[a] = std::max(hi[a], double(xyz[v * 3 + a]));
    }
  double sum = 0;
  for (int a = 0; a < 3; ++a) sum += (hi[a] - lo[a]) * (hi[a] - lo[a]);
  return std::sqrt(sum);
}

inline double frame0_diagonal(const tdct::MeshSequence& s) { return bbox_diagonal(s.frame(0), s.vertex_count); }

struct Distortion {
  double rmse_percent = 0;          // mean over frames of the per-frame vertex rmse, % of the diagonal
  double max_error_percent = 0;     // largest vertex error, % of the diagonal
  double kg_percent = 0;            // Karni & Gotsman
  double max_coordinate_error = 0;  // largest single-coordinate error, model units
};

// METRICS.md distortion of `decoded` (F x V x 3) against `reference`.
inline Distortion measure(const tdct::MeshSequence& reference, const std::vector<float>& decoded, double diagonal) {
  const uint32_t V = reference.vertex_count, F = reference.frame_count;
  double rmse_sum = 0, max_squared = 0, error_squared = 0, spread_squared = 0, max_coordinate = 0;
  for (uint32_t f = 0; f < F; ++f) {
    const float* a = reference.frame(f);
    const float* b = decoded.data() + size_t(f) * V * 3;
    double centroid[3] = {0, 0, 0};
    for (uint32_t v = 0; v < V; ++v)
      for (int k = 0; k < 3; ++k) centroid[k] += a[v * 3 + k];
    for (double& c : centroid) c /= V;
    double frame_squared = 0;
    for (uint32_t v = 0; v < V; ++v) {
      double vertex_squared = 0;
      for (int k = 0; k < 3; ++k) {
        const double e = double(a[v * 3 + k]) - double(b[v * 3 + k]);
        const double d = double(a[v * 3 + k]) - centroid[k];
        vertex_squared += e * e;
        spread_squared += d * d;
        max_coordinate = std::max(max_coordinate, std::fabs(e));
      }
      frame_squared += vertex_squared;
      max_squared = std::max(max_squared, vertex_squared);
    }
    error_squared += frame_squared;
    rmse_sum += std::sqrt(frame_squared / V);
  }
  Distortion d;
  d.rmse_percent = 100.0 * rmse_sum / F / diagonal;
  d.max_error_percent = 100.0 * std::sqrt(max_squared) / diagonal;
  d.kg_percent = spread_squared > 0 ? 100.0 * std::sqrt(error_squared) / std::sqrt(spread_squared) : 0.0;
  d.max_coordinate_error = max_coordinate;
  return d;
}

}  // namespace tdct_bench
