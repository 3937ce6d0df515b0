// The field step's per-face arithmetic (steps 2 and 3 of the heat method:
// X = -∇u/|∇u| per face, its integrated divergence per vertex), shared by
// the scalar loop (field_step.cpp) and the AVX2 kernel (field_avx2.cpp),
// which computes the same operations in the same order, bit for bit.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "heat/solver_impl.h"
#include "tuning.h"

namespace heatgeo::core::heat {

using Frame = HeatSolver::Impl::FaceFrame;
using Column = HeatSolver::Impl::FieldColumn;

// -area · ∇u/|∇u| for one face's gradient (gx, gy), into (xx, xy); false
// where u is flat or not finite there (no direction: X = 0). Far from the
// source gx² + gy² can underflow long before gx and gy do, and full-range
// heat peaks near 1e290, where it overflows: such gradients (outside
// [1e-140, 1e140]) are scaled before squaring, by 1 / 2^e for m's exponent
// e. A power of 2 is exact, so the direction comes out bit for bit as from
// the gradient unscaled, and a heat scaled by a power of 2 (as scaleToPeak
// scales it) gives the same distances as one that is not.
inline bool areaWeightedDirection(double gx, double gy, double area, double& xx, double& xy) {
  const double m = std::max(std::abs(gx), std::abs(gy));
  if (!(m > 0) || !std::isfinite(m)) return false;
  if (m < 1e-140 || m > 1e140) {
    // Biased exponents: m's is e (0 if subnormal, at most 2046: m is
    // finite), 1 / 2^(e - 1023)'s is 2046 - e (at least 1: normal).
    const std::uint64_t e = std::bit_cast<std::uint64_t>(m) >> 52;
    const double f = std::bit_cast<double>((e == 2046 ? 1 : 2046 - e) << 52);
    gx *= f;
    gy *= f;
  }
  const double s = -area / std::sqrt(gx * gx + gy * gy);
  xx = gx * s;
  xy = gy * s;
  return true;
}

// A face's corners in the field step's vertex-major copies: each corner's
// kc values of u and of the divergence and, with far-field sets, its kc
// stages (null without).
struct FaceCorners {
  std::array<const double*, 3> u;
  std::array<double*, 3> d;
  std::array<const std::uint8_t*, 3> s{};
  FaceCorners(const Triangle& t, const double* ut, double* dt, const std::uint8_t* stages,
              std::size_t kc)
      : u{ut + t[0] * kc, ut + t[1] * kc, ut + t[2] * kc},
        d{dt + t[0] * kc, dt + t[1] * kc, dt + t[2] * kc} {
    if (stages != nullptr) s = {stages + t[0] * kc, stages + t[1] * kc, stages + t[2] * kc};
  }
};

// The loads at a face's corners, asked for tuning::kFieldPrefetch faces
// ahead: faces come in about the order of their rows, but not closely
// enough for the hardware to guess which rows are next.
inline void prefetchCorners(const Triangle& t, const double* ut, double* dt,
                            const std::uint8_t* stages, const double* ut_next, std::size_t kc) {
  for (std::uint32_t v : t) {
    __builtin_prefetch(ut + v * kc);
    __builtin_prefetch(dt + v * kc, 1);
    if (stages != nullptr) __builtin_prefetch(stages + v * kc);
    if (ut_next != nullptr) __builtin_prefetch(ut_next + v * kc);
  }
}

// Column j's values at face t's corners: for a far-field set, those of the
// field of the highest stage at its corners (false where that is untrusted).
inline bool cornerValues(const Triangle& t, const FaceCorners& fc, const Column& col, std::size_t j,
                         double& a, double& b, double& c) {
  a = fc.u[0][j], b = fc.u[1][j], c = fc.u[2][j];
  if (fc.s[0] == nullptr || col.stage == nullptr) return true;
  const std::uint8_t st = std::max({fc.s[0][j], fc.s[1][j], fc.s[2][j]});
  if (st == kUntrusted) return false;
  if (st > 0) {
    const double* field = (*col.fields)[st];
    const std::ptrdiff_t stride = (*col.strides)[st];
    a = field[t[0] * stride];
    b = field[t[1] * stride];
    c = field[t[2] * stride];
  }
  return true;
}

// Column j's share of face t in the divergence, as accumulateDivergence
// computes it (the field step's scalar loop).
inline void addFaceColumn(const Frame& g, const Triangle& t, const FaceCorners& fc,
                          const Column& col, std::size_t j) {
  double a, b, c;
  if (!cornerValues(t, fc, col, j, a, b, c)) return;
  const double gx = g.gradX(a, b, c);
  const double gy = g.gradY(a, b, c);
  double xx, xy;
  if (!areaWeightedDirection(gx, gy, g.area, xx, xy)) return;
  fc.d[0][j] += -g.gx1 * xx + g.gy[0] * xy;
  fc.d[1][j] += g.gx1 * xx + g.gy[1] * xy;
  fc.d[2][j] += -0.0 * xx + g.gy[2] * xy;
}

// Whether the AVX2 kernel runs: where the CPU has it (the library is built
// for x86-64's SSE2 baseline) and HEATGEO_NO_AVX2 is not in the environment.
bool fieldAvx2Enabled();

// The field step of kc >= 4 columns with AVX2, faces [face_begin,
// face_end): `ut` and `dt` hold kc values per vertex (vertex-major);
// `stages` (null if no far-field set) kc stage bytes per vertex (0 for plain
// columns), `ut_next` each vertex's value in the field of the stage after
// its own, and cols[j] column j's later fields.
void fieldsAvx2(const std::vector<Triangle>& faces, const Frame* frames, std::size_t face_begin,
                std::size_t face_end, const double* ut, double* dt, std::size_t kc,
                const std::uint8_t* stages, const double* ut_next, const Column* cols);

}  // namespace heatgeo::core::heat
