#include "compact_kernels.h"

#include <immintrin.h>

#include <cstdlib>

namespace heatgeo::core::detail {
namespace {

// Four compact entries widened (widen, four at once).
__attribute__((target("avx2"))) inline __m256d widen4(const std::uint32_t* p) {
  const __m128i w = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
  return _mm256_castsi256_pd(_mm256_slli_epi64(_mm256_cvtepu32_epi64(w), 32));
}

// A compact entry widened into all four lanes: the 32 bits broadcast to
// every half of every lane straight from memory (a load, no shuffle), then
// each lane shifted up by 32. (Widening in a general register and moving it
// over took two shuffle-port operations per entry, the kernels' bottleneck.)
__attribute__((target("avx2,fma"))) inline __m256d broadcastWide(const std::uint32_t* p) {
  return _mm256_castsi256_pd(_mm256_slli_epi64(_mm256_set1_epi32(static_cast<int>(*p)), 32));
}

}  // namespace

extern const bool kAvx2 =
    std::getenv("HEATGEO_NO_AVX2") == nullptr && __builtin_cpu_supports("avx2");
extern const bool kAvx2Fma = kAvx2 && __builtin_cpu_supports("fma");

__attribute__((target("avx2"))) double compactDotAvx2(const std::uint32_t* a, const double* b,
                                                      int size) {
  __m256d sum = _mm256_setzero_pd();
  int i = 0;
  for (; i + 4 <= size; i += 4) {
    sum = _mm256_add_pd(sum, _mm256_mul_pd(widen4(a + i), _mm256_loadu_pd(b + i)));
  }
  alignas(32) double s[4];
  _mm256_store_pd(s, sum);
  for (; i < size; ++i) s[0] += widen(a[i]) * b[i];
  return (s[0] + s[1]) + (s[2] + s[3]);
}
__attribute__((target("avx2"))) void compactAxpyAvx2(double* w, const std::uint32_t* c, double y,
                                                     int size) {
  const __m256d yv = _mm256_set1_pd(y);
  int i = 0;
  for (; i + 4 <= size; i += 4) {
    _mm256_storeu_pd(w + i,
                     _mm256_add_pd(_mm256_loadu_pd(w + i), _mm256_mul_pd(widen4(c + i), yv)));
  }
  for (; i < size; ++i) w[i] += widen(c[i]) * y;
}

// t = B b_d into work (nsrow × 8), B's columns from their diagonals down.
__attribute__((target("avx2,fma"))) void compactTimes8(const std::uint32_t* c, int nscol, int nsrow,
                                                       const double* yd, double* work) {
  const __m256d zero = _mm256_setzero_pd();
  for (int i = 0; i < nsrow; ++i) {
    _mm256_storeu_pd(work + 8 * i, zero);
    _mm256_storeu_pd(work + 8 * i + 4, zero);
  }
  int j = 0;
  for (; j + 4 <= nscol; j += 4) {
    const std::uint32_t* c0 = c;
    const std::uint32_t* c1 = c0 + (nsrow - j);
    const std::uint32_t* c2 = c1 + (nsrow - j - 1);
    const std::uint32_t* c3 = c2 + (nsrow - j - 2);
    c = c3 + (nsrow - j - 3);
    const double* y = yd + 8 * j;
    const __m256d a0 = _mm256_loadu_pd(y), b0 = _mm256_loadu_pd(y + 4);
    const __m256d a1 = _mm256_loadu_pd(y + 8), b1 = _mm256_loadu_pd(y + 12);
    const __m256d a2 = _mm256_loadu_pd(y + 16), b2 = _mm256_loadu_pd(y + 20);
    const __m256d a3 = _mm256_loadu_pd(y + 24), b3 = _mm256_loadu_pd(y + 28);
    // Rows j..j+2: the top of the four columns' triangle.
    for (int i = j; i < j + 3; ++i) {
      double* w = work + 8 * i;
      __m256d lo = _mm256_loadu_pd(w), hi = _mm256_loadu_pd(w + 4);
      const __m256d l0 = broadcastWide(&c0[i - j]);
      lo = _mm256_fmadd_pd(l0, a0, lo);
      hi = _mm256_fmadd_pd(l0, b0, hi);
      if (i >= j + 1) {
        const __m256d l1 = broadcastWide(&c1[i - j - 1]);
        lo = _mm256_fmadd_pd(l1, a1, lo);
        hi = _mm256_fmadd_pd(l1, b1, hi);
      }
      if (i >= j + 2) {
        const __m256d l2 = broadcastWide(&c2[i - j - 2]);
        lo = _mm256_fmadd_pd(l2, a2, lo);
        hi = _mm256_fmadd_pd(l2, b2, hi);
      }
      _mm256_storeu_pd(w, lo);
      _mm256_storeu_pd(w + 4, hi);
    }
    for (int i = j + 3; i < nsrow; ++i) {
      double* w = work + 8 * i;
      __m256d lo = _mm256_loadu_pd(w), hi = _mm256_loadu_pd(w + 4);
      const __m256d l0 = broadcastWide(&c0[i - j]), l1 = broadcastWide(&c1[i - j - 1]);
      const __m256d l2 = broadcastWide(&c2[i - j - 2]), l3 = broadcastWide(&c3[i - j - 3]);
      lo = _mm256_fmadd_pd(l0, a0, lo);
      hi = _mm256_fmadd_pd(l0, b0, hi);
      lo = _mm256_fmadd_pd(l1, a1, lo);
      hi = _mm256_fmadd_pd(l1, b1, hi);
      lo = _mm256_fmadd_pd(l2, a2, lo);
      hi = _mm256_fmadd_pd(l2, b2, hi);
      lo = _mm256_fmadd_pd(l3, a3, lo);
      hi = _mm256_fmadd_pd(l3, b3, hi);
      _mm256_storeu_pd(w, lo);
      _mm256_storeu_pd(w + 4, hi);
    }
  }
  for (; j < nscol; ++j) {
    const __m256d a = _mm256_loadu_pd(yd + 8 * j), b = _mm256_loadu_pd(yd + 8 * j + 4);
    for (int i = j; i < nsrow; ++i) {
      double* w = work + 8 * i;
      const __m256d l = broadcastWide(&c[i - j]);
      _mm256_storeu_pd(w, _mm256_fmadd_pd(l, a, _mm256_loadu_pd(w)));
      _mm256_storeu_pd(w + 4, _mm256_fmadd_pd(l, b, _mm256_loadu_pd(w + 4)));
    }
    c += nsrow - j;
  }
}

// z_d = B' w, w nsrow × 8 (work), into yd (nscol × 8).
__attribute__((target("avx2,fma"))) void compactTransposeTimes8(const std::uint32_t* c, int nscol,
                                                                int nsrow, const double* work,
                                                                double* yd) {
  int j = 0;
  for (; j + 4 <= nscol; j += 4) {
    const std::uint32_t* c0 = c;
    const std::uint32_t* c1 = c0 + (nsrow - j);
    const std::uint32_t* c2 = c1 + (nsrow - j - 1);
    const std::uint32_t* c3 = c2 + (nsrow - j - 2);
    c = c3 + (nsrow - j - 3);
    __m256d a0 = _mm256_setzero_pd(), b0 = a0, a1 = a0, b1 = a0, a2 = a0, b2 = a0, a3 = a0, b3 = a0;
    for (int i = j; i < j + 3; ++i) {
      const __m256d lo = _mm256_loadu_pd(work + 8 * i), hi = _mm256_loadu_pd(work + 8 * i + 4);
      const __m256d l0 = broadcastWide(&c0[i - j]);
      a0 = _mm256_fmadd_pd(l0, lo, a0);
      b0 = _mm256_fmadd_pd(l0, hi, b0);
      if (i >= j + 1) {
        const __m256d l1 = broadcastWide(&c1[i - j - 1]);
        a1 = _mm256_fmadd_pd(l1, lo, a1);
        b1 = _mm256_fmadd_pd(l1, hi, b1);
      }
      if (i >= j + 2) {
        const __m256d l2 = broadcastWide(&c2[i - j - 2]);
        a2 = _mm256_fmadd_pd(l2, lo, a2);
        b2 = _mm256_fmadd_pd(l2, hi, b2);
      }
    }
    for (int i = j + 3; i < nsrow; ++i) {
      const __m256d lo = _mm256_loadu_pd(work + 8 * i), hi = _mm256_loadu_pd(work + 8 * i + 4);
      const __m256d l0 = broadcastWide(&c0[i - j]), l1 = broadcastWide(&c1[i - j - 1]);
      const __m256d l2 = broadcastWide(&c2[i - j - 2]), l3 = broadcastWide(&c3[i - j - 3]);
      a0 = _mm256_fmadd_pd(l0, lo, a0);
      b0 = _mm256_fmadd_pd(l0, hi, b0);
      a1 = _mm256_fmadd_pd(l1, lo, a1);
      b1 = _mm256_fmadd_pd(l1, hi, b1);
      a2 = _mm256_fmadd_pd(l2, lo, a2);
      b2 = _mm256_fmadd_pd(l2, hi, b2);
      a3 = _mm256_fmadd_pd(l3, lo, a3);
      b3 = _mm256_fmadd_pd(l3, hi, b3);
    }
    double* z = yd + 8 * j;
    _mm256_storeu_pd(z, a0);
    _mm256_storeu_pd(z + 4, b0);
    _mm256_storeu_pd(z + 8, a1);
    _mm256_storeu_pd(z + 12, b1);
    _mm256_storeu_pd(z + 16, a2);
    _mm256_storeu_pd(z + 20, b2);
    _mm256_storeu_pd(z + 24, a3);
    _mm256_storeu_pd(z + 28, b3);
  }
  for (; j < nscol; ++j) {
    // Two sums for every other row: one chain of FMAs waited on each
    // row's latency.
    __m256d a = _mm256_setzero_pd(), b = a, a2 = a, b2 = a;
    int i = j;
    for (; i + 1 < nsrow; i += 2) {
      const __m256d l = broadcastWide(&c[i - j]), l2 = broadcastWide(&c[i + 1 - j]);
      a = _mm256_fmadd_pd(l, _mm256_loadu_pd(work + 8 * i), a);
      b = _mm256_fmadd_pd(l, _mm256_loadu_pd(work + 8 * i + 4), b);
      a2 = _mm256_fmadd_pd(l2, _mm256_loadu_pd(work + 8 * i + 8), a2);
      b2 = _mm256_fmadd_pd(l2, _mm256_loadu_pd(work + 8 * i + 12), b2);
    }
    if (i < nsrow) {
      const __m256d l = broadcastWide(&c[i - j]);
      a = _mm256_fmadd_pd(l, _mm256_loadu_pd(work + 8 * i), a);
      b = _mm256_fmadd_pd(l, _mm256_loadu_pd(work + 8 * i + 4), b);
    }
    _mm256_storeu_pd(yd + 8 * j, _mm256_add_pd(a, a2));
    _mm256_storeu_pd(yd + 8 * j + 4, _mm256_add_pd(b, b2));
    c += nsrow - j;
  }
}

}  // namespace heatgeo::core::detail
