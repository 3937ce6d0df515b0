// The raw buffer: a web frontend's typed arrays behind a 24-byte header, all
// little-endian, every header field a uint32 so a DataView reads it directly:
//
//   offset  0  magic          "HGEO"
//   offset  4  version        1
//   offset  8  position type  1 = float32, 2 = float64
//   offset 12  index type     1 = uint32
//   offset 16  vertex count   nv
//   offset 20  face count     nf (triangles)
//   offset 24  positions      nv × 3 × (4 or 8) bytes, x y z per vertex
//   then       indices        nf × 3 × 4 bytes, 0-based
//
// The total size must be exactly 24 + 3·nv·sizeof(position) + 12·nf: no
// trailing bytes. Offsets stay aligned for Float32Array / Float64Array /
// Uint32Array views over the same ArrayBuffer (24 is a multiple of 8).
#include <string>

#include "io_internal.h"

namespace heatgeo::core::detail {
namespace {

constexpr std::string_view kFormat = "raw";
constexpr std::size_t kHeaderBytes = 24;

}  // namespace

ReadResult readRaw(std::string_view bytes, const ReadLimits& limits) {
  MeshBuilder builder(kFormat, limits);
  if (bytes.size() < kHeaderBytes)
    builder.fail(ErrorCode::kInvalidInput, Where::byte(bytes.size()),
                 "truncated: shorter than the 24-byte header");
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  if (std::memcmp(data, "HGEO", 4) != 0)
    builder.fail(ErrorCode::kInvalidInput, Where::byte(0), "the magic is not \"HGEO\"");
  const auto version = loadLE<std::uint32_t>(data + 4);
  if (version != 1)
    builder.fail(ErrorCode::kUnsupportedFormat, Where::byte(4),
                 "version " + std::to_string(version) + " (only version 1 is supported)");
  const auto position_type = loadLE<std::uint32_t>(data + 8);
  if (position_type != 1 && position_type != 2)
    builder.fail(ErrorCode::kUnsupportedFormat, Where::byte(8),
                 "position type " + std::to_string(position_type) +
                     " (1 = float32 and 2 = float64 are supported)");
  const auto index_type = loadLE<std::uint32_t>(data + 12);
  if (index_type != 1)
    builder.fail(ErrorCode::kUnsupportedFormat, Where::byte(12),
                 "index type " + std::to_string(index_type) + " (1 = uint32 is supported)");
  const std::uint64_t nv = loadLE<std::uint32_t>(data + 16);
  const std::uint64_t nf = loadLE<std::uint32_t>(data + 20);
  if (nv > builder.limits().max_vertices)
    builder.fail(ErrorCode::kTooLarge, Where::byte(16),
                 "declares " + std::to_string(nv) + " vertices, over the limit of " +
                     std::to_string(builder.limits().max_vertices));
  if (nf > builder.limits().max_faces)
    builder.fail(ErrorCode::kTooLarge, Where::byte(20),
                 "declares " + std::to_string(nf) + " faces, over the limit of " +
                     std::to_string(builder.limits().max_faces));
  const std::uint64_t coord = position_type == 1 ? 4 : 8;
  // 32-bit counts: these products cannot overflow 64 bits.
  const std::uint64_t expected = kHeaderBytes + 3 * nv * coord + 12 * nf;
  if (bytes.size() < expected)
    builder.fail(ErrorCode::kInvalidInput, Where::byte(bytes.size()),
                 "truncated: the header declares " + std::to_string(expected) +
                     " bytes but the input has " + std::to_string(bytes.size()));
  if (bytes.size() > expected)
    builder.fail(ErrorCode::kInvalidInput, Where::byte(expected),
                 std::to_string(bytes.size() - expected) + " bytes of trailing data");

  builder.reserve(nv, nf);
  const unsigned char* p = data + kHeaderBytes;
  for (std::uint64_t v = 0; v < nv; ++v, p += 3 * coord) {
    const Where where = Where::byte(static_cast<std::uint64_t>(p - data));
    if (coord == 4)
      builder.addVertex(loadLE<float>(p), loadLE<float>(p + 4), loadLE<float>(p + 8), where);
    else
      builder.addVertex(loadLE<double>(p), loadLE<double>(p + 8), loadLE<double>(p + 16), where);
  }
  for (std::uint64_t f = 0; f < nf; ++f, p += 12) {
    builder.addTriangle(loadLE<std::uint32_t>(p), loadLE<std::uint32_t>(p + 4),
                        loadLE<std::uint32_t>(p + 8), f, nv,
                        Where::byte(static_cast<std::uint64_t>(p - data)));
  }
  return builder.finish(MeshFormat::kRaw);
}

std::string writeRaw(const Mesh& mesh) {
  std::string out;
  out.reserve(kHeaderBytes + mesh.vertices.size() * 24 + mesh.faces.size() * 12);
  out += "HGEO";
  storeLE(out, std::uint32_t{1});
  storeLE(out, std::uint32_t{2});  // float64: exact
  storeLE(out, std::uint32_t{1});
  storeLE(out, static_cast<std::uint32_t>(mesh.vertices.size()));
  storeLE(out, static_cast<std::uint32_t>(mesh.faces.size()));
  for (const Vec3& v : mesh.vertices)
    for (double c : v) storeLE(out, c);
  for (const Triangle& f : mesh.faces)
    for (std::uint32_t i : f) storeLE(out, i);
  return out;
}

}  // namespace heatgeo::core::detail
