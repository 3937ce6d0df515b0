// Invariants every geodesic path must keep, for the path tests: each point's
// xyz is its face and weights, each point lies on the face of the next one
// (so the segment between them lies on that face), the length is the sum of
// the segments, source first and target last.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "heatgeo/geodesic_path.h"
#include "heatgeo/mesh.h"

namespace heatgeo::test {

inline core::Vec3 at(const core::Mesh& m, const core::SurfacePoint& p) {
  core::Vec3 x{0, 0, 0};
  for (int k = 0; k < 3; ++k) {
    for (int c = 0; c < 3; ++c) x[c] += p.bary[k] * m.vertices[m.faces[p.face][k]][c];
  }
  return x;
}

inline double dist3(const core::Vec3& a, const core::Vec3& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}

// Distance from x to triangle f (brute force over a fine parametrisation is
// too slow; the closest point of a triangle, Ericson's region test).
inline double distanceToFace(const core::Mesh& m, std::uint32_t f, const core::Vec3& x) {
  const core::Vec3& a = m.vertices[m.faces[f][0]];
  const core::Vec3& b = m.vertices[m.faces[f][1]];
  const core::Vec3& c = m.vertices[m.faces[f][2]];
  auto sub = [](const core::Vec3& u, const core::Vec3& v) {
    return core::Vec3{u[0] - v[0], u[1] - v[1], u[2] - v[2]};
  };
  auto dot = [](const core::Vec3& u, const core::Vec3& v) {
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
  };
  auto lerp = [](const core::Vec3& o, const core::Vec3& d, double t) {
    return core::Vec3{o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]};
  };
  const core::Vec3 ab = sub(b, a), ac = sub(c, a), ap = sub(x, a);
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return dist3(x, a);
  const core::Vec3 bp = sub(x, b);
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return dist3(x, b);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return dist3(x, lerp(a, ab, d1 / (d1 - d3)));
  const core::Vec3 cp = sub(x, c);
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return dist3(x, c);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return dist3(x, lerp(a, ac, d2 / (d2 - d6)));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return dist3(x, lerp(b, sub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6))));
  }
  const double denom = 1 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  return dist3(x, core::Vec3{a[0] + ab[0] * v + ac[0] * w, a[1] + ab[1] * v + ac[1] * w,
                             a[2] + ab[2] * v + ac[2] * w});
}

// `scale`: a length of the mesh (its mean edge, say) for the tolerances.
inline void expectValidPath(const core::Mesh& m, const core::GeodesicPath& path,
                            const core::Vec3& source, const core::Vec3& target, double scale) {
  ASSERT_FALSE(path.points.empty());
  const double tol = 1e-9 * scale;
  EXPECT_LE(dist3(path.points.front().xyz, source), tol);
  EXPECT_LE(dist3(path.points.back().xyz, target), tol);
  double length = 0;
  for (std::size_t k = 0; k < path.points.size(); ++k) {
    const core::PathPoint& p = path.points[k];
    ASSERT_LT(p.point.face, m.faces.size());
    double sum = 0;
    for (double b : p.point.bary) {
      EXPECT_GE(b, -1e-12);
      sum += b;
    }
    EXPECT_NEAR(sum, 1.0, 1e-12);
    EXPECT_LE(dist3(at(m, p.point), p.xyz), tol) << "point " << k;
    if (k > 0) {
      EXPECT_LE(distanceToFace(m, p.point.face, path.points[k - 1].xyz), tol)
          << "points " << k - 1 << " and " << k << " share no face";
      length += dist3(path.points[k - 1].xyz, p.xyz);
    }
  }
  EXPECT_NEAR(path.length, length, 1e-12 * (1 + length));
}

}  // namespace heatgeo::test
