// Reading meshes: one entry point for every format, chosen by name, by file
// extension or by sniffing the bytes. Every reader treats its input as
// untrusted: counts are checked against what the input can actually hold and
// against ReadLimits before anything is allocated, and every error names the
// format, the element and the line (text formats) or byte offset (binary).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "heatgeo/mesh.h"

namespace heatgeo::core {

// kRaw is the web frontend's typed arrays behind a 24-byte little-endian
// header of six uint32: magic "HGEO", version 1, position type (1 = float32,
// 2 = float64), index type (1 = uint32), vertex count nv, face count nf; then
// nv·3 positions and nf·3 0-based indices. The size must be exactly
// 24 + 3·nv·sizeof(position) + 12·nf. (docs/formats.md has the rest.)
// kXyz is a point cloud as text: one point a line, x y z first (further
// numeric columns, such as normals or colours, are ignored), '#' comments,
// and optionally a first line holding only the point count (.pts).
enum class MeshFormat { kAuto, kOff, kObj, kPly, kStl, kJson, kRaw, kXyz };

// "off", "obj", "ply", "stl", "json", "raw", "xyz" or "pts" (case-insensitive);
// nullopt otherwise.
std::optional<MeshFormat> formatFromName(std::string_view name);
// From a path's extension (".off", ".OBJ", ...); nullopt when unknown.
std::optional<MeshFormat> formatFromExtension(const std::filesystem::path& path);
// From the content's first bytes; throws Error(kUnsupportedFormat) when no
// format matches.
MeshFormat sniffFormat(std::string_view bytes);
std::string_view formatName(MeshFormat format);

struct ReadLimits {
  std::uint64_t max_bytes = std::uint64_t{2} << 30;
  std::uint64_t max_vertices = 50'000'000;
  std::uint64_t max_faces = 100'000'000;
  // Accept an input without faces (a PLY with no face element, xyz, JSON
  // {"points": ...}, raw with nf = 0) as a point cloud: a Mesh of at least 3
  // points and no faces (point_cloud.h). Off: such an input is refused as a
  // mesh without faces.
  bool point_clouds = false;
};

struct ReadStats {
  MeshFormat format = MeshFormat::kAuto;  // the format actually read
  std::size_t welded_vertices = 0;        // STL: vertices merged as bit-identical copies
  std::size_t dropped_faces = 0;          // faces with fewer than 3 distinct vertices
  std::size_t polygons_triangulated = 0;  // faces with more than 3 vertices, fan-split
};

struct ReadResult {
  Mesh mesh;
  ReadStats stats;
};

// Parses `bytes` as `format` (kAuto: sniff). The result passes validateMesh,
// or with limits.point_clouds is a point cloud of at least 3 finite points.
// Throws Error with kInvalidInput (malformed, truncated, trailing garbage),
// kInvalidMesh (NaN/Inf, index out of range, no faces), kTooLarge (over a
// limit) or kUnsupportedFormat.
ReadResult readMesh(std::string_view bytes, MeshFormat format = MeshFormat::kAuto,
                    const ReadLimits& limits = {});

// Reads a file; kAuto picks the format from the extension, then by sniffing.
// Throws Error(kIo) when the file cannot be read, else as readMesh.
ReadResult readMeshFile(const std::filesystem::path& path, MeshFormat format = MeshFormat::kAuto,
                        const ReadLimits& limits = {});

// Serializes a mesh (for tests, round trips and the CLI's convert). OFF, OBJ
// and JSON print the shortest decimal that round-trips each double, PLY is
// binary little-endian with double positions, raw uses float64: all exact.
// STL is binary float32 (lossy); a coordinate beyond float32's range throws
// Error(kInvalidMesh). kAuto throws Error(kUnsupportedFormat).
std::string writeMesh(const Mesh& mesh, MeshFormat format);

}  // namespace heatgeo::core
