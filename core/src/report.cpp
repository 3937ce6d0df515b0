// The validation report: counts carried over from the reader, plus geometry
// (bounding box, degenerate faces, mean edge length) and topology.
#include "heatgeo/report.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "heatgeo/error.h"

namespace heatgeo::core {
namespace {

Vec3 sub(const Vec3& a, const Vec3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
double dot(const Vec3& a, const Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

}  // namespace

MeshReport makeReport(const Mesh& mesh, const ReadStats& stats, const CloudTriangulation* cloud) {
  MeshReport r;
  if (mesh.faces.empty()) {
    std::shared_ptr<const CloudTriangulation> own;
    if (cloud == nullptr) {
      own = triangulateCloud(mesh);
      cloud = own.get();
    } else {
      validatePointCloud(mesh);
      if (!cloud->isOf(mesh.vertices)) {
        throw Error(ErrorCode::kInvalidInput, "the triangulation is not this cloud's");
      }
    }
    r.point_cloud = true;
    r.spacing = pointSpacing(mesh.vertices);
    r.topology.components = cloud->components;
  } else {
    validateMesh(mesh);  // a public precondition: always checked
    r.topology = analyzeTopology(mesh);
  }
  r.format = stats.format;
  r.vertices = mesh.numVertices();
  r.faces = mesh.numFaces();
  r.welded_vertices = stats.welded_vertices;
  r.dropped_faces = stats.dropped_faces;
  r.polygons_triangulated = stats.polygons_triangulated;

  const BoundingBox box = boundingBox(mesh);
  r.bbox_min = box.min;
  r.bbox_max = box.max;

  std::vector<std::uint64_t> edges;
  edges.reserve(3 * mesh.faces.size());
  for (const Triangle& f : mesh.faces) {
    const Vec3& a = mesh.vertices[f[0]];
    const Vec3& b = mesh.vertices[f[1]];
    const Vec3& c = mesh.vertices[f[2]];
    const Vec3 ab = sub(b, a), ac = sub(c, a), bc = sub(c, b);
    const double longest2 = std::max({dot(ab, ab), dot(ac, ac), dot(bc, bc)});
    const Vec3 n = cross(ab, ac);
    const double area = 0.5 * std::sqrt(dot(n, n));
    // "<=" so that a triangle whose corners coincide (area 0, longest 0) counts.
    if (area <= kDegenerateAreaRatio * longest2) ++r.degenerate_faces;
    for (int k = 0; k < 3; ++k) {
      std::uint32_t u = f[k], v = f[(k + 1) % 3];
      if (u > v) std::swap(u, v);
      edges.push_back(std::uint64_t{u} << 32 | v);
    }
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  double total = 0;
  for (std::uint64_t e : edges) {
    const Vec3 d = sub(mesh.vertices[e >> 32], mesh.vertices[e & 0xFFFFFFFFu]);
    total += std::sqrt(dot(d, d));
  }
  r.mean_edge_length = edges.empty() ? 0 : total / static_cast<double>(edges.size());
  return r;
}

}  // namespace heatgeo::core
