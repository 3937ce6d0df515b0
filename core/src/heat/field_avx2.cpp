// The field step's AVX2 kernel: four columns per instruction, the
// operations of areaWeightedDirection and of the scalar loop in the same
// order (docs/performance-solver.md#field-step).
#include <immintrin.h>

#include <cstdlib>
#include <cstring>
#include <limits>

#include "heat/field_kernels.h"

namespace heatgeo::core::heat {

bool fieldAvx2Enabled() {
  static const bool enabled =
      std::getenv("HEATGEO_NO_AVX2") == nullptr && __builtin_cpu_supports("avx2");
  return enabled;
}

namespace {

// A face corner's values in four columns (see fieldsAvx2): `own` (its own
// stage's) where its stage `bytes` equals the face's `st`, those at `next`
// (the next stage's) where it is one below; lanes where it is neither are
// set in `far_below`.
__attribute__((target("avx2"))) inline __m256d cornerAtStage(__m128i bytes, __m256i st, __m256d own,
                                                             const double* next,
                                                             __m256i& far_below) {
  const __m256i s64 = _mm256_cvtepu8_epi64(bytes);
  const __m256i at = _mm256_cmpeq_epi64(s64, st);
  const __m256i below = _mm256_cmpeq_epi64(_mm256_add_epi64(s64, _mm256_set1_epi64x(1)), st);
  far_below = _mm256_or_si256(
      far_below, _mm256_andnot_si256(_mm256_or_si256(at, below), _mm256_set1_epi64x(-1)));
  if (_mm256_movemask_pd(_mm256_castsi256_pd(below)) == 0) return own;
  return _mm256_blendv_pd(_mm256_loadu_pd(next), own, _mm256_castsi256_pd(at));
}

// A face takes every column's values from the field of the highest stage
// at its corners (untrusted: no direction), as in the scalar loop: a corner
// at that stage reads ut, a corner one stage below it ut_next, and a group
// of four columns with a corner further below (rare) reads the fields
// themselves. Where all of a group's stages are 0 (most faces) it runs as a
// plain one. The rescaling of gradients outside [1e-140, 1e140] is
// vectorized too: with full-range heat that is most faces. No FMA, so that
// results are bit for bit the scalar loop's.
}  // namespace

__attribute__((target("avx2"))) void fieldsAvx2(const std::vector<Triangle>& faces,
                                                const Frame* frames, std::size_t face_begin,
                                                std::size_t face_end, const double* ut, double* dt,
                                                std::size_t kc, const std::uint8_t* stages,
                                                const double* ut_next, const Column* cols) {
  const __m256d small = _mm256_set1_pd(1e-140), large = _mm256_set1_pd(1e140);
  const __m256d negative_zero = _mm256_set1_pd(-0.0), zero = _mm256_setzero_pd();
  const __m256d infinity = _mm256_set1_pd(std::numeric_limits<double>::infinity());
  const __m256i e2046 = _mm256_set1_epi64x(2046), one = _mm256_set1_epi64x(1);
  const std::size_t vector_cols = kc / 4 * 4;
  for (std::size_t f = face_begin; f < face_end; ++f) {
    const Triangle& t = faces[f];
    const Frame& g = frames[f];
    if (f + tuning::kFieldPrefetch < face_end) {
      prefetchCorners(faces[f + tuning::kFieldPrefetch], ut, dt, stages, ut_next, kc);
    }
    const FaceCorners fc(t, ut, dt, stages, kc);
    const double* n0 = stages ? ut_next + t[0] * kc : nullptr;
    const double* n1 = stages ? ut_next + t[1] * kc : nullptr;
    const double* n2 = stages ? ut_next + t[2] * kc : nullptr;
    const __m256d gx1 = _mm256_set1_pd(g.gx1), neg_gx1 = _mm256_set1_pd(-g.gx1);
    const __m256d gy0 = _mm256_set1_pd(g.gy[0]), gy1 = _mm256_set1_pd(g.gy[1]),
                  gy2 = _mm256_set1_pd(g.gy[2]);
    const __m256d neg_area = _mm256_set1_pd(-g.area);
    for (std::size_t j = 0; j < vector_cols; j += 4) {
      __m256d a = _mm256_loadu_pd(fc.u[0] + j), b = _mm256_loadu_pd(fc.u[1] + j),
              c = _mm256_loadu_pd(fc.u[2] + j);
      __m256d trusted = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
      if (stages != nullptr) {
        std::uint32_t w0, w1, w2;
        std::memcpy(&w0, fc.s[0] + j, 4);
        std::memcpy(&w1, fc.s[1] + j, 4);
        std::memcpy(&w2, fc.s[2] + j, 4);
        if ((w0 | w1 | w2) != 0) {
          const __m128i b0 = _mm_cvtsi32_si128(static_cast<int>(w0));
          const __m128i b1 = _mm_cvtsi32_si128(static_cast<int>(w1));
          const __m128i b2 = _mm_cvtsi32_si128(static_cast<int>(w2));
          const __m256i st = _mm256_cvtepu8_epi64(_mm_max_epu8(_mm_max_epu8(b0, b1), b2));
          trusted = _mm256_castsi256_pd(_mm256_xor_si256(
              _mm256_cmpeq_epi64(st, _mm256_set1_epi64x(kUntrusted)), _mm256_set1_epi64x(-1)));
          // Per corner: at the face's stage (ut), or one below it (ut_next).
          __m256i far_below = _mm256_setzero_si256();
          a = cornerAtStage(b0, st, a, n0 + j, far_below);
          b = cornerAtStage(b1, st, b, n1 + j, far_below);
          c = cornerAtStage(b2, st, c, n2 + j, far_below);
          if (_mm256_movemask_pd(_mm256_and_pd(trusted, _mm256_castsi256_pd(far_below))) != 0) {
            alignas(32) double av[4], bv[4], cv[4];
            for (std::size_t l = 0; l < 4; ++l) {
              cornerValues(t, fc, cols[j + l], j + l, av[l], bv[l], cv[l]);
            }
            a = _mm256_load_pd(av);
            b = _mm256_load_pd(bv);
            c = _mm256_load_pd(cv);
          }
        }
      }
      __m256d gx = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(neg_gx1, a), _mm256_mul_pd(gx1, b)),
                                 _mm256_mul_pd(negative_zero, c));
      __m256d gy = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(gy0, a), _mm256_mul_pd(gy1, b)),
                                 _mm256_mul_pd(gy2, c));
      // areaWeightedDirection, lane by lane: m = max(|gx|, |gy|); no
      // direction unless 0 < m < inf; outside [1e-140, 1e140] gx and gy
      // scaled by 1 / 2^(e - 1023), e m's biased exponent (m is normal here).
      const __m256d m =
          _mm256_max_pd(_mm256_andnot_pd(negative_zero, gx), _mm256_andnot_pd(negative_zero, gy));
      const __m256d valid =
          _mm256_and_pd(trusted, _mm256_and_pd(_mm256_cmp_pd(m, zero, _CMP_GT_OQ),
                                               _mm256_cmp_pd(m, infinity, _CMP_LT_OQ)));
      if (_mm256_movemask_pd(valid) == 0) continue;
      const __m256d ordinary =
          _mm256_and_pd(_mm256_cmp_pd(m, small, _CMP_GE_OQ), _mm256_cmp_pd(m, large, _CMP_LE_OQ));
      if (_mm256_movemask_pd(ordinary) != 0xf) {
        const __m256i e = _mm256_srli_epi64(_mm256_castpd_si256(m), 52);
        const __m256i top = _mm256_cmpeq_epi64(e, e2046);
        const __m256i scale_exponent = _mm256_blendv_epi8(_mm256_sub_epi64(e2046, e), one, top);
        const __m256d scale = _mm256_castsi256_pd(_mm256_slli_epi64(scale_exponent, 52));
        const __m256d rescale = _mm256_andnot_pd(ordinary, valid);
        gx = _mm256_blendv_pd(gx, _mm256_mul_pd(gx, scale), rescale);
        gy = _mm256_blendv_pd(gy, _mm256_mul_pd(gy, scale), rescale);
      }
      const __m256d s = _mm256_div_pd(
          neg_area, _mm256_sqrt_pd(_mm256_add_pd(_mm256_mul_pd(gx, gx), _mm256_mul_pd(gy, gy))));
      const __m256d xx = _mm256_mul_pd(gx, s), xy = _mm256_mul_pd(gy, s);
      // Faces without a direction add nothing (not even +0 to a -0).
      const __m256d add0 = _mm256_add_pd(_mm256_mul_pd(neg_gx1, xx), _mm256_mul_pd(gy0, xy));
      const __m256d add1 = _mm256_add_pd(_mm256_mul_pd(gx1, xx), _mm256_mul_pd(gy1, xy));
      const __m256d add2 = _mm256_add_pd(_mm256_mul_pd(negative_zero, xx), _mm256_mul_pd(gy2, xy));
      const __m256d old0 = _mm256_loadu_pd(fc.d[0] + j), old1 = _mm256_loadu_pd(fc.d[1] + j),
                    old2 = _mm256_loadu_pd(fc.d[2] + j);
      _mm256_storeu_pd(fc.d[0] + j, _mm256_blendv_pd(old0, _mm256_add_pd(old0, add0), valid));
      _mm256_storeu_pd(fc.d[1] + j, _mm256_blendv_pd(old1, _mm256_add_pd(old1, add1), valid));
      _mm256_storeu_pd(fc.d[2] + j, _mm256_blendv_pd(old2, _mm256_add_pd(old2, add2), valid));
    }
    for (std::size_t j = vector_cols; j < kc; ++j) addFaceColumn(g, t, fc, cols[j], j);
  }
}

}  // namespace heatgeo::core::heat
