// The compact kernels of the supernodal solve (FactorOptions::compact),
// and the dot product its loops share. The library is built for x86-64's
// SSE2 baseline; these take AVX2 (and FMA for eight right-hand sides) where
// the CPU has it, chosen once at start-up. HEATGEO_NO_AVX2 in the
// environment keeps the baseline (a CTest entry runs the Cholesky tests so).
// Evidence: docs/performance-factor.md#compact-kernels.
#pragma once

#include <cstdint>

#include "factor_layout.h"

namespace heatgeo::core::detail {

// Whether the CPU (and the environment) lets the kernels take AVX2, and
// AVX2 with FMA.
extern const bool kAvx2;
extern const bool kAvx2Fma;

inline double value(double v) {
  return v;
}
inline double value(std::uint32_t compact) {
  return widen(compact);
}

// The sum of a[i] b[i] over [from, to), in four partial sums: one running
// sum is a chain of dependent adds (no vectorizing without reassociation), a
// few cycles per entry.
template <class Entry>
inline double dot(const Entry* a, const double* b, int from, int to) {
  double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
  int i = from;
  for (; i + 4 <= to; i += 4) {
    s0 += value(a[i]) * b[i];
    s1 += value(a[i + 1]) * b[i + 1];
    s2 += value(a[i + 2]) * b[i + 2];
    s3 += value(a[i + 3]) * b[i + 3];
  }
  for (; i < to; ++i) s0 += value(a[i]) * b[i];
  return (s0 + s1) + (s2 + s3);
}

// compactDot and compactAxpy with AVX2: four entries widened per
// instruction pair, no FMA, dot's four partial sums in the four lanes, so
// that both give the baseline's results bit for bit.
__attribute__((target("avx2"))) double compactDotAvx2(const std::uint32_t* a, const double* b,
                                                      int size);
__attribute__((target("avx2"))) void compactAxpyAvx2(double* w, const std::uint32_t* c, double y,
                                                     int size);

// The sum of widen(a[i]) b[i] over [0, size).
inline double compactDot(const std::uint32_t* a, const double* b, int size) {
  return kAvx2 ? compactDotAvx2(a, b, size) : dot(a, b, 0, size);
}
// w[i] += widen(c[i]) y over [0, size).
inline void compactAxpy(double* w, const std::uint32_t* c, double y, int size) {
  if (kAvx2) {
    compactAxpyAvx2(w, c, y, size);
    return;
  }
  for (int i = 0; i < size; ++i) w[i] += widen(c[i]) * y;
}

// Eight right-hand sides on a compact inverted block (needs kAvx2Fma): the
// block read as it is stored, four columns at a time, each row's eight
// values two registers. Column j of the block holds rows j..nsrow-1; `work`
// and `yd` hold rows of 8 doubles. Results differ from decoding the block
// into doubles at round-off (FMA, and the order of the sums).
// t = B b_d into work (nsrow × 8).
__attribute__((target("avx2,fma"))) void compactTimes8(const std::uint32_t* c, int nscol, int nsrow,
                                                       const double* yd, double* work);
// z_d = B' w, w nsrow × 8 (work), into yd (nscol × 8).
__attribute__((target("avx2,fma"))) void compactTransposeTimes8(const std::uint32_t* c, int nscol,
                                                                int nsrow, const double* work,
                                                                double* yd);

}  // namespace heatgeo::core::detail
