// The closest point of a triangle to a point: Ericson, "Real-Time Collision
// Detection" (2005), Sec. 5.1.5, by Voronoi regions of the corners, edges
// and face, with barycentric weights as output.
#include <algorithm>
#include <array>
#include <limits>

#include "heatgeo/surface_locator.h"

namespace heatgeo::core {
namespace {

double dot(const Vec3& a, const Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
Vec3 sub(const Vec3& a, const Vec3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}

// The parameter in [0, 1] of p's projection on segment a + s (b - a).
double segmentParam(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = sub(b, a);
  const double len2 = dot(ab, ab);
  if (!(len2 > 0)) return 0;
  const double s = dot(sub(p, a), ab) / len2;
  return s < 0 ? 0 : (s > 1 ? 1 : s);
}

double distance2(const Vec3& p, const std::array<double, 3>& w, const Vec3& a, const Vec3& b,
                 const Vec3& c) {
  double d2 = 0;
  for (int i = 0; i < 3; ++i) {
    const double x = w[0] * a[i] + w[1] * b[i] + w[2] * c[i] - p[i];
    d2 += x * x;
  }
  return d2;
}

// A triangle without a proper interior (coincident or collinear corners):
// the closest point of its three edges.
std::array<double, 3> closestOnEdges(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const double s = segmentParam(p, a, b), t = segmentParam(p, b, c), u = segmentParam(p, c, a);
  const std::array<std::array<double, 3>, 3> candidates{{
      {1 - s, s, 0},
      {0, 1 - t, t},
      {u, 0, 1 - u},
  }};
  std::array<double, 3> best = candidates[0];
  double best_d2 = std::numeric_limits<double>::infinity();
  for (const auto& w : candidates) {
    const double d2 = distance2(p, w, a, b, c);
    if (d2 < best_d2) best_d2 = d2, best = w;
  }
  return best;
}

}  // namespace

std::array<double, 3> closestOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b,
                                        const Vec3& c) {
  const Vec3 ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return {1, 0, 0};
  const Vec3 bp = sub(p, b);
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return {0, 1, 0};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0 && d1 - d3 > 0) {
    const double v = d1 / (d1 - d3);
    return {1 - v, v, 0};
  }
  const Vec3 cp = sub(p, c);
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return {0, 0, 1};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0 && d2 - d6 > 0) {
    const double w = d2 / (d2 - d6);
    return {1 - w, 0, w};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0 && (d4 - d3) + (d5 - d6) > 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0, 1 - w, w};
  }
  const double sum = va + vb + vc;
  // Round-off can leave a weight slightly negative where p projects onto an
  // edge; the region tests above catch every proper edge case.
  if (!(sum > 0) || va < 0 || vb < 0 || vc < 0) return closestOnEdges(p, a, b, c);
  const double v = vb / sum, w = vc / sum;
  return {std::max(0.0, 1 - v - w), v, w};
}

}  // namespace heatgeo::core
