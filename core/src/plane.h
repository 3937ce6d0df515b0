// Two-dimensional vectors for triangles laid out in the plane (the intrinsic
// refinement unfolds faces to trace straight lines across them).
#pragma once

#include <algorithm>
#include <cmath>

namespace heatgeo::core::detail {

struct Vec2 {
  double x = 0, y = 0;
};
inline Vec2 operator+(Vec2 a, Vec2 b) {
  return {a.x + b.x, a.y + b.y};
}
inline Vec2 operator-(Vec2 a, Vec2 b) {
  return {a.x - b.x, a.y - b.y};
}
inline Vec2 operator*(double s, Vec2 a) {
  return {s * a.x, s * a.y};
}
inline double cross(Vec2 a, Vec2 b) {
  return a.x * b.y - a.y * b.x;
}
inline double norm(Vec2 a) {
  return std::hypot(a.x, a.y);
}
inline double dot(Vec2 a, Vec2 b) {
  return a.x * b.x + a.y * b.y;
}

// The third corner of a triangle on the left of a→b, |ca| = la, |cb| = lb.
inline Vec2 apex(Vec2 a, Vec2 b, double la, double lb) {
  const Vec2 ab = b - a;
  const double base = norm(ab);
  const double x = (base * base + la * la - lb * lb) / (2 * base);
  const double y = std::sqrt(std::max(0.0, la * la - x * x));
  const Vec2 e = (1.0 / base) * ab;
  return a + x * e + y * Vec2{-e.y, e.x};
}

}  // namespace heatgeo::core::detail
