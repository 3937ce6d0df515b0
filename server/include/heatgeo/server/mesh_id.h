// Content-derived mesh IDs. The ID is the SHA-256 (hex) of a canonical form:
// the parsed mesh in a fixed binary layout (so the same mesh sent as OFF, OBJ
// or PLY, with any whitespace or comments, gets the same ID) followed by the
// preparation options that change results. Uploading the same mesh with the
// same options again therefore finds the stored one instead of preparing twice.
#pragma once

#include <string>
#include <string_view>

#include "heatgeo/heat_solver.h"
#include "heatgeo/mesh.h"

namespace heatgeo::server {

// The options a client chooses at upload; part of the mesh's identity.
struct MeshOptions {
  double time_factor = 1.0;
  core::BoundaryCondition boundary = core::BoundaryCondition::kAverage;
  core::LaplacianKind laplacian = core::LaplacianKind::kAuto;

  core::PrepareOptions prepareOptions() const;
};

std::string_view boundaryName(core::BoundaryCondition b);  // "neumann", "dirichlet", "average"
// Parses a boundary name (case-sensitive); false when unknown.
bool parseBoundary(std::string_view name, core::BoundaryCondition& out);
// "cotan", "intrinsic_delaunay", "intrinsic_delaunay_refined", "auto" (the name is
// part of the mesh ID: the refinement's bounds are those of PrepareOptions'
// defaults, so changing them needs a new name).
std::string_view laplacianName(core::LaplacianKind k);
bool parseLaplacian(std::string_view name, core::LaplacianKind& out);

// The canonical binary form of a mesh (also what storage writes):
//   "HGMESH01" | u64 V | u64 F | V × 3 f64 | F × 3 u32, all little-endian,
// with -0.0 written as +0.0 so equal meshes give equal bytes.
std::string canonicalMeshBytes(const core::Mesh& mesh);
// Inverse of canonicalMeshBytes; throws core::Error(kIo) when malformed.
core::Mesh meshFromCanonicalBytes(std::string_view bytes);

// Hex SHA-256 of canonical bytes + "\n" + options in a fixed text form.
std::string meshId(std::string_view canonical_bytes, const MeshOptions& options);

// True for 64 lowercase hex digits (what meshId returns).
bool isValidMeshId(std::string_view id);

}  // namespace heatgeo::server
