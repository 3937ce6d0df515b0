#include "heatgeo/mesh.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "heatgeo/error.h"

namespace heatgeo::core {

BoundingBox boundingBox(const Mesh& mesh) {
  BoundingBox box;
  if (mesh.vertices.empty()) return box;
  box.min = box.max = mesh.vertices.front();
  for (const Vec3& v : mesh.vertices) {
    for (int k = 0; k < 3; ++k) {
      box.min[k] = std::min(box.min[k], v[k]);
      box.max[k] = std::max(box.max[k], v[k]);
    }
  }
  return box;
}

void validateMesh(const Mesh& mesh) {
  if (mesh.faces.empty()) {
    throw Error(ErrorCode::kInvalidMesh, "mesh has no faces");
  }
  if (mesh.vertices.size() > std::size_t{UINT32_MAX}) {
    throw Error(ErrorCode::kTooLarge, "mesh has more than 2^32-1 vertices");
  }
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    for (double c : mesh.vertices[v]) {
      if (!std::isfinite(c)) {
        throw Error(ErrorCode::kInvalidMesh,
                    "vertex " + std::to_string(v) + " has a non-finite coordinate");
      }
    }
  }
  const std::size_t n = mesh.vertices.size();
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Triangle& t = mesh.faces[f];
    for (std::uint32_t v : t) {
      if (v >= n) {
        throw Error(ErrorCode::kInvalidMesh, "face " + std::to_string(f) + " refers to vertex " +
                                                 std::to_string(v) + " but the mesh has " +
                                                 std::to_string(n) + " vertices");
      }
    }
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      throw Error(ErrorCode::kInvalidMesh,
                  "face " + std::to_string(f) + " repeats a vertex (fewer than 3 distinct)");
    }
  }
}

}  // namespace heatgeo::core
