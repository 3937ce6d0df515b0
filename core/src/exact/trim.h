// Window against window on one edge (after Mitchell, Mount & Papadimitriou
// 1987 and Surazhsky et al. 2005, Sec. 3.3): where another window reaches a
// point of the edge by a shorter path, no shortest path goes through that
// point from this window's source, so that part of the window is cut away.
// Only the newcomer is cut, never the window it is compared with, so a
// window already propagated stays as it was; both are kept where they tie.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>

namespace heatgeo::core::exact {

// A window's distance along its edge's line: sigma + |(x, 0) - (sx, sy)|.
struct Front {
  double sx, sy, sigma;
  double at(double x) const { return sigma + std::sqrt((x - sx) * (x - sx) + sy * sy); }
};

struct Interval {
  double lo, hi;
};

// At most kMaxPieces disjoint intervals in increasing order. When a cut
// would need more, the piece is kept whole (a window kept is never wrong).
struct Pieces {
  static constexpr std::size_t kMaxPieces = 8;
  std::array<Interval, kMaxPieces> item;  // the first `count` are set
  std::size_t count = 0;
};

// The x in (lo, hi) where a and b are equal: the roots of
// 4 d^2 |x - b.s|^2 = (A x + C)^2 (squaring a.at(x) = b.at(x) twice);
// spurious roots only add a split point. Returns how many were written.
inline int crossings(const Front& a, const Front& b, double lo, double hi, double out[2]) {
  const double d = a.sigma - b.sigma;
  const double big_a = 2 * (a.sx - b.sx);
  const double bp = b.sx * b.sx + b.sy * b.sy - a.sx * a.sx - a.sy * a.sy;
  double roots[2];
  int n = 0;
  if (d == 0) {
    if (big_a != 0) roots[n++] = -bp / big_a;
  } else {
    const double c = bp + d * d;
    const double qa = 4 * d * d - big_a * big_a;
    const double qb = -8 * d * d * b.sx - 2 * big_a * c;
    const double qc = 4 * d * d * (b.sx * b.sx + b.sy * b.sy) - c * c;
    if (qa == 0) {
      if (qb != 0) roots[n++] = -qc / qb;
    } else {
      const double disc = qb * qb - 4 * qa * qc;
      if (disc >= 0) {
        const double q = -0.5 * (qb + std::copysign(std::sqrt(disc), qb));
        roots[n++] = q / qa;
        if (q != 0) roots[n++] = qc / q;
      }
    }
  }
  int m = 0;
  for (int i = 0; i < n; ++i) {
    if (roots[i] > lo && roots[i] < hi) out[m++] = roots[i];
  }
  if (m == 2 && out[0] > out[1]) std::swap(out[0], out[1]);
  return m;
}

// Appends [lo, hi] to `out`, merged with the last piece where they touch.
inline void addPiece(Pieces& out, double lo, double hi) {
  if (hi <= lo) return;
  if (out.count > 0 && out.item[out.count - 1].hi >= lo) {
    out.item[out.count - 1].hi = std::max(out.item[out.count - 1].hi, hi);
    return;
  }
  out.item[out.count++] = Interval{lo, hi};
}

// Removes from `pieces` the points of [o_lo, o_hi] where `other` is shorter
// than `self` by more than rel_slack of the distance (judged at the middle
// of each stretch between crossings).
inline void cutPieces(const Front& self, const Front& other, double o_lo, double o_hi,
                      double rel_slack, Pieces& pieces) {
  const double lo_all = std::max(pieces.item[0].lo, o_lo);
  const double hi_all = std::min(pieces.item[pieces.count - 1].hi, o_hi);
  if (!(hi_all > lo_all)) return;
  // `other` is at least sigma + |sy| anywhere; `self` is convex, so at most
  // its larger end value: when the first is not below the second, no cut.
  if (other.sigma + std::abs(other.sy) >= std::max(self.at(lo_all), self.at(hi_all))) return;
  Pieces out;
  const auto add = [&out](double lo, double hi) { addPiece(out, lo, hi); };
  if (pieces.count == 1) {
    // Most often: one piece, which the comparison leaves whole (two thirds
    // of the calls on the test meshes), so nothing is rebuilt then.
    double cut[4] = {lo_all, 0, 0, 0};
    const int m = crossings(self, other, lo_all, hi_all, cut + 1);
    cut[m + 1] = hi_all;
    bool keep[3];
    bool whole = true;
    for (int k = 0; k <= m; ++k) {
      const double mid = 0.5 * (cut[k] + cut[k + 1]);
      const double mine = self.at(mid);
      keep[k] = !(other.at(mid) < mine * (1 - rel_slack));
      whole = whole && keep[k];
    }
    if (whole) return;
    const Interval p = pieces.item[0];
    add(p.lo, lo_all);
    for (int k = 0; k <= m; ++k) {
      if (keep[k]) add(cut[k], cut[k + 1]);
    }
    add(hi_all, p.hi);
    pieces = out;
    return;
  }
  for (std::size_t i = 0; i < pieces.count; ++i) {
    const Interval p = pieces.item[i];
    const double lo = std::max(p.lo, o_lo), hi = std::min(p.hi, o_hi);
    // A cut adds at most five pieces; those after this one need a place each.
    const std::size_t later = pieces.count - i - 1;
    if (!(hi > lo) || out.count + 5 + later > Pieces::kMaxPieces) {
      add(p.lo, p.hi);
      continue;
    }
    double cut[4] = {lo, 0, 0, 0};
    const int m = crossings(self, other, lo, hi, cut + 1);
    cut[m + 1] = hi;
    add(p.lo, lo);
    for (int k = 0; k <= m; ++k) {
      const double mid = 0.5 * (cut[k] + cut[k + 1]);
      const double mine = self.at(mid);
      if (!(other.at(mid) < mine * (1 - rel_slack))) add(cut[k], cut[k + 1]);
    }
    add(hi, p.hi);
  }
  pieces = out;
}

}  // namespace heatgeo::core::exact
