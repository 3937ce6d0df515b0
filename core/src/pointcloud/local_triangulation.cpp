// The point-cloud Laplacian's local triangulations (point_cloud.h).
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "heatgeo/error.h"
#include "heatgeo/point_cloud.h"
#include "neighborhoods.h"

namespace heatgeo::core {
namespace {

using detail::forEachNeighborhood;
using detail::point3;

struct Vertex2 {
  double x, y;
  int label;  // the neighbour whose bisector the edge from here lies on; -1: the box
};

// The Voronoi cell of the origin among `q` (Sutherland-Hodgman clipping of a
// box by each bisector), then the Delaunay triangles at the origin: one for
// each cell corner between the bisectors of two neighbours, counterclockwise.
void delaunayStar(const std::vector<std::array<double, 2>>& q, double box,
                  std::vector<std::pair<int, int>>& out) {
  std::vector<Vertex2> cell{{-box, -box, -1}, {box, -box, -1}, {box, box, -1}, {-box, box, -1}};
  std::vector<Vertex2> next;
  for (std::size_t j = 0; j < q.size(); ++j) {
    const double qx = q[j][0], qy = q[j][1], c = 0.5 * (qx * qx + qy * qy);
    // Inside: points nearer the origin than q_j (x·q <= |q|²/2).
    auto side = [&](const Vertex2& v) { return v.x * qx + v.y * qy - c; };
    next.clear();
    for (std::size_t i = 0; i < cell.size(); ++i) {
      const Vertex2& p = cell[i];
      const Vertex2& r = cell[(i + 1) % cell.size()];
      const double sp = side(p), sr = side(r);
      if (sp <= 0) next.push_back(p);
      if ((sp <= 0) != (sr <= 0)) {
        const double t = sp / (sp - sr);
        const Vertex2 cut{p.x + t * (r.x - p.x), p.y + t * (r.y - p.y), 0};
        // Leaving: the edge from the cut runs along the bisector; entering:
        // along p → r's own edge.
        next.push_back({cut.x, cut.y, sp <= 0 ? static_cast<int>(j) : p.label});
      }
    }
    cell.swap(next);
    if (cell.size() < 3) return;  // the origin's cell vanished (coincident points)
  }
  for (std::size_t i = 0; i < cell.size(); ++i) {
    const int a = cell[(i + cell.size() - 1) % cell.size()].label, b = cell[i].label;
    if (a >= 0 && b >= 0 && a != b) out.emplace_back(a, b);
  }
}

// The stars' triangles, each once (in the orientation of the first star
// that has it, in point order): a triangle found from two or three of its
// corners would glue copies of itself into the cover, pockets that only
// loop flips make Delaunay and whose loop faces' gradients then run across
// the true one (nine real meshes' vertices as clouds, summed mean relative
// errors: 50.1% with repeats, 48.2% once; sphere966 4.16% against 1.74%).
Mesh uniqueTriangles(
    const std::vector<Vec3>& points,
    const std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>>& star) {
  struct Keyed {
    std::array<std::uint32_t, 3> key;  // sorted corners
    Triangle face;
  };
  std::vector<Keyed> all;
  std::size_t total = 0;
  for (const auto& s : star) total += s.size();
  all.reserve(total);
  for (std::size_t i = 0; i < star.size(); ++i) {
    for (const auto& [a, b] : star[i]) {
      if (a == b) continue;
      const Triangle t{static_cast<std::uint32_t>(i), a, b};
      std::array<std::uint32_t, 3> key = t;
      std::sort(key.begin(), key.end());
      all.push_back({key, t});
    }
  }
  std::stable_sort(all.begin(), all.end(),
                   [](const Keyed& x, const Keyed& y) { return x.key < y.key; });
  Mesh soup;
  soup.vertices = points;
  soup.faces.reserve(all.size() / 2);
  for (std::size_t j = 0; j < all.size(); ++j) {
    if (j == 0 || all[j].key != all[j - 1].key) soup.faces.push_back(all[j].face);
  }
  return soup;
}

}  // namespace

void validatePointCloud(const Mesh& cloud) {
  if (!cloud.faces.empty()) throw Error(ErrorCode::kInvalidMesh, "a point cloud has no faces");
  if (cloud.vertices.size() < 3) {
    throw Error(ErrorCode::kInvalidMesh, "point cloud has fewer than 3 points");
  }
  if (cloud.vertices.size() > std::size_t{UINT32_MAX}) {
    throw Error(ErrorCode::kTooLarge, "point cloud has more than 2^32-1 points");
  }
  for (std::size_t v = 0; v < cloud.vertices.size(); ++v) {
    for (double c : cloud.vertices[v]) {
      if (!std::isfinite(c)) {
        throw Error(ErrorCode::kInvalidMesh,
                    "point " + std::to_string(v) + " has a non-finite coordinate");
      }
    }
  }
}

std::vector<std::vector<std::uint32_t>> nearestNeighbors(const std::vector<Vec3>& points,
                                                         std::size_t k, unsigned threads) {
  std::vector<std::vector<std::uint32_t>> out(points.size());
  forEachNeighborhood(points, k, threads,
                      [&](std::size_t i, const std::vector<std::uint32_t>& nb,
                          const std::vector<double>&) { out[i] = nb; });
  return out;
}

Mesh localTriangulationSoup(const std::vector<Vec3>& points, std::size_t k, unsigned threads) {
  const std::size_t n = points.size();
  // Faces per point, gathered per point so that threads write apart.
  std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>> star(n);
  forEachNeighborhood(
      points, k, threads,
      [&](std::size_t i, const std::vector<std::uint32_t>& nb, const std::vector<double>& dist2) {
        if (nb.empty()) return;
        const Eigen::Vector3d p = point3(points[i]);
        const double far2 = dist2.back();
        const detail::TangentFrame frame = detail::tangentFrame(points, i, nb);
        const Eigen::Vector3d &u = frame.u, &w = frame.w;
        std::vector<std::array<double, 2>> q;
        std::vector<std::uint32_t> which;
        q.reserve(nb.size());
        for (std::size_t j = 0; j < nb.size(); ++j) {
          if (!(dist2[j] > 1e-18 * far2)) continue;  // coincident with the point
          const Eigen::Vector3d d = point3(points[nb[j]]) - p;
          {
            const double x = d.dot(u), y = d.dot(w), r = std::hypot(x, y);
            if (!(r > 1e-9 * d.norm())) continue;
            // Along the tangent direction, at the point's 3D distance.
            const double scale = d.norm() / r;
            q.push_back({x * scale, y * scale});
          }
          which.push_back(nb[j]);
        }
        if (q.size() < 2) return;
        std::vector<std::pair<int, int>> tris;
        delaunayStar(q, 1e3 * std::sqrt(far2), tris);
        for (const auto& [a, b] : tris) star[i].emplace_back(which[a], which[b]);
      });
  return uniqueTriangles(points, star);
}

PointSpacing pointSpacing(const std::vector<Vec3>& points, unsigned threads) {
  if (points.size() < 2) {
    throw Error(ErrorCode::kInvalidMesh, "spacing needs at least 2 points");
  }
  std::vector<double> nearest(points.size());
  forEachNeighborhood(points, 1, threads,
                      [&](std::size_t i, const std::vector<std::uint32_t>&,
                          const std::vector<double>& dist2) { nearest[i] = std::sqrt(dist2[0]); });
  PointSpacing s;
  s.min = *std::min_element(nearest.begin(), nearest.end());
  s.max = *std::max_element(nearest.begin(), nearest.end());
  double sum = 0;
  for (double d : nearest) sum += d;
  s.mean = sum / static_cast<double>(nearest.size());
  return s;
}

}  // namespace heatgeo::core
