// Dequantisation of the affine maps and the per-vertex prediction, in the exact float32 operation order the
// spec defines. The encoder runs these same functions to close its prediction loop.
#pragma once
#include <cstdint>
#include <cstring>

#include "tdct_format.h"

namespace tdct {

// A cluster's map for one frame, dequantised: p = L (x0 - c) + offset (positions) or p = L x0 (directions).
struct AffineMap {
  float linear[9];  // row-major 3x3
  float offset[3];  // c + t
};

inline float affine_step(uint32_t step_log2) {
  float step = 1.0f;
  for (uint32_t i = 0; i < step_log2; ++i) step *= 0.5f;
  return step;
}

// Quantized coefficients of the identity map, the implicit map of frame 0.
inline void identity_quantized(uint32_t step_log2, int32_t q[12]) {
  std::memset(q, 0, 12 * sizeof(int32_t));
  q[0] = q[5] = q[10] = int32_t(1) << step_log2;
}

inline AffineMap dequantize_affine(const int32_t q[12], uint32_t step_log2, const float center[3], float scale) {
  const float step = affine_step(step_log2);
  const float translation_step = scale * step;
  AffineMap map;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) map.linear[r * 3 + c] = float(q[r * 4 + c]) * step;
    map.offset[r] = center[r] + float(q[r * 4 + 3]) * translation_step;
  }
  return map;
}

inline void predict_affine(const AffineMap& m, const float center[3], const float x0[3], float out[3]) {
  const float d0 = x0[0] - center[0], d1 = x0[1] - center[1], d2 = x0[2] - center[2];
  for (int r = 0; r < 3; ++r) {
    const float* l = m.linear + r * 3;
    out[r] = ((l[0] * d0 + l[1] * d1) + l[2] * d2) + m.offset[r];
  }
}

inline void predict_linear(const AffineMap& m, const float x0[3], float out[3]) {
  for (int r = 0; r < 3; ++r) {
    const float* l = m.linear + r * 3;
    out[r] = (l[0] * x0[0] + l[1] * x0[1]) + l[2] * x0[2];
  }
}

inline void predict(uint32_t predictor, const AffineMap& m, const float center[3], const float x0[3],
                    float out[3]) {
  if (predictor == format::kPredictAffine)
    predict_affine(m, center, x0, out);
  else if (predictor == format::kPredictLinear)
    predict_linear(m, x0, out);
  else
    std::memcpy(out, x0, 3 * sizeof(float));
}

}  // namespace tdct
