// A triangle mesh as plain arrays: the form every reader produces and every
// operator consumes. Vertex order is the file's order; it is never reordered,
// so distances come back indexed exactly as the caller's vertices.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace heatgeo::core {

using Vec3 = std::array<double, 3>;
using Triangle = std::array<std::uint32_t, 3>;

struct Mesh {
  std::vector<Vec3> vertices;
  std::vector<Triangle> faces;

  std::size_t numVertices() const { return vertices.size(); }
  std::size_t numFaces() const { return faces.size(); }
};

// Checks what every algorithm assumes: at least one face, finite coordinates,
// face indices in range, three distinct vertices per face. Throws
// Error(kInvalidMesh) naming the first offending vertex or face.
void validateMesh(const Mesh& mesh);

// The axis-aligned box around every vertex (all zeros for no vertices).
struct BoundingBox {
  Vec3 min{0, 0, 0};
  Vec3 max{0, 0, 0};
};
BoundingBox boundingBox(const Mesh& mesh);

}  // namespace heatgeo::core
