// Procedural meshes with known geometry, for tests, benchmarks and the CLI.
// All are deterministic: the same arguments give bit-identical meshes.
#pragma once

#include <cstdint>

#include "heatgeo/mesh.h"

namespace heatgeo::core {

// Icosahedron subdivided 1-to-4 `level` times and projected to the sphere of
// `radius` about the origin: 10·4^level + 2 vertices.
Mesh icosphere(int level, double radius = 1.0);

// Regular grid on [0, width] × [0, height] in the z = 0 plane, nx × ny cells,
// each split into two triangles along alternating diagonals.
Mesh grid(int nx, int ny, double width = 1.0, double height = 1.0);

// An irregular triangulation of [0, size]²: grid vertices jittered by up to
// `jitter` of a cell (boundary vertices slide along the boundary only) with
// diagonals chosen at random. `seed` fixes the randomness.
Mesh irregularSquare(int n, double size = 1.0, double jitter = 0.3, std::uint32_t seed = 1);

// Open cylinder of `radius` and `length` along z: `around` vertices per ring,
// `along` segments (`along + 1` rings).
Mesh cylinder(int around, int along, double radius = 1.0, double length = 1.0);

// Flat disk of `radius` in z = 0: `rings` concentric rings around a center vertex.
Mesh disk(int rings, double radius = 1.0);

// Torus about the z axis: major radius R, minor radius r.
Mesh torus(int major_segments, int minor_segments, double major_radius = 1.0,
           double minor_radius = 0.3);

// 1-to-4 midpoint subdivision (positions interpolated, not smoothed).
Mesh subdivide(const Mesh& mesh);

// Several meshes as one, vertex indices offset: disconnected components.
Mesh concatenate(const Mesh& a, const Mesh& b);

// Splits a random `fraction` of the faces into three at a random interior point
// near an edge, producing slivers and needles. `seed` fixes the randomness.
Mesh addSlivers(const Mesh& mesh, double fraction, std::uint32_t seed = 1);

}  // namespace heatgeo::core
