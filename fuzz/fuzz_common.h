// The shared body of the fuzz targets: read the input as one format and check
// what the readers promise, so a wrong answer is a crash just as a memory error
// is. Only heatgeo::core::Error may escape a reader; anything else (bad_alloc,
// length_error, a JSON library exception) reaches libFuzzer and fails the run.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "heatgeo/error.h"
#include "heatgeo/io.h"

namespace heatgeo_fuzz {

using namespace heatgeo::core;

[[noreturn]] inline void broken(const char* what) {
  std::fprintf(stderr, "fuzz invariant violated: %s\n", what);
  std::abort();
}

inline void checkMesh(const ReadResult& r, bool point_clouds) {
  const Mesh& m = r.mesh;
  if (m.faces.empty() && !point_clouds) broken("a mesh without faces was accepted");
  if (m.faces.empty() && m.vertices.size() < 3) broken("a cloud of under 3 points was accepted");
  for (const Vec3& v : m.vertices)
    for (double c : v)
      if (!std::isfinite(c)) broken("a non-finite coordinate was accepted");
  for (const Triangle& f : m.faces) {
    for (std::uint32_t i : f)
      if (i >= m.vertices.size()) broken("a face index is out of range");
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) broken("a face repeats a vertex");
  }
}

// Reads `data` as `format`; on success checks the mesh and that writing it back
// in the same format reads back identically (STL: float32, so counts only).
// `point_clouds`: inputs without faces are accepted (ReadLimits::point_clouds).
inline int fuzzOne(const std::uint8_t* data, std::size_t size, MeshFormat format,
                   bool point_clouds = false) {
  // Small limits keep each execution fast; the limit paths get exercised too.
  ReadLimits limits;
  limits.max_bytes = 1 << 20;
  limits.max_vertices = 100'000;
  limits.max_faces = 200'000;
  limits.point_clouds = point_clouds;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  ReadResult r;
  try {
    r = readMesh(bytes, format, limits);
  } catch (const Error& e) {
    switch (e.code()) {
      case ErrorCode::kInvalidInput:
      case ErrorCode::kInvalidMesh:
      case ErrorCode::kTooLarge:
      case ErrorCode::kUnsupportedFormat:
        break;
      default:
        broken("a reader threw an error code it must not");
    }
    if (std::string_view(e.what()).empty()) broken("an error without a message");
    return 0;
  }
  checkMesh(r, point_clouds);
  if (format != MeshFormat::kAuto && r.stats.format != format) broken("stats.format is wrong");
  const MeshFormat written = r.stats.format;
  std::string rewritten;
  try {
    rewritten = writeMesh(r.mesh, written);
  } catch (const Error& e) {
    // The one mesh a writer may refuse: coordinates beyond float32 for STL.
    if (written == MeshFormat::kStl && e.code() == ErrorCode::kInvalidMesh) return 0;
    throw;
  }
  ReadLimits back_limits;
  back_limits.point_clouds = point_clouds;
  ReadResult back = readMesh(rewritten, written, back_limits);
  if (back.mesh.faces.size() != r.mesh.faces.size()) broken("round trip changed the face count");
  if (written != MeshFormat::kStl &&
      (back.mesh.vertices != r.mesh.vertices || back.mesh.faces != r.mesh.faces))
    broken("round trip changed the mesh");
  return 0;
}

}  // namespace heatgeo_fuzz
