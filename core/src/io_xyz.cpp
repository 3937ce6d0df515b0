// Point clouds as text (.xyz, .pts): one point a line, "x y z" and any
// further numeric columns (normals, intensity, colour: ignored); '#'
// comments and blank lines; a first line holding a single integer is the
// point count (the .pts convention), which must then match.
#include <string>

#include "io_internal.h"

namespace heatgeo::core::detail {
namespace {

constexpr std::string_view kFormat = "XYZ";

}  // namespace

ReadResult readXyz(std::string_view bytes, const ReadLimits& limits) {
  MeshBuilder builder(kFormat, limits);
  LineCursor lines(bytes, '#');
  std::string_view line;
  bool first = true;
  std::int64_t declared = -1;
  while (lines.nextNonBlank(line)) {
    const Where where = Where::line(lines.lineNo());
    Tokens tokens(line);
    std::string_view token[3];
    for (auto& t : token) t = tokens.next();
    if (first && token[1].empty()) {
      first = false;
      if (!parseInt(token[0], declared) || declared < 0) {
        builder.fail(ErrorCode::kInvalidInput, where,
                     "expected a point count or x y z, got " + quoted(token[0]));
      }
      // A point takes at least 6 bytes ("0 0 0\n").
      checkDeclaredCount(kFormat, where, "points", static_cast<std::uint64_t>(declared),
                         builder.limits().max_vertices, lines.remainingBytes(), 6);
      builder.reserve(static_cast<std::uint64_t>(declared), 0);
      continue;
    }
    first = false;
    double xyz[3];
    for (int k = 0; k < 3; ++k) {
      if (token[k].empty()) {
        builder.fail(ErrorCode::kInvalidInput, where,
                     "a point needs 3 coordinates, the line has " + std::to_string(k));
      }
      if (!parseDouble(token[k], xyz[k])) {
        builder.fail(ErrorCode::kInvalidInput, where, "not a number: " + quoted(token[k]));
      }
    }
    for (std::string_view extra = tokens.next(); !extra.empty(); extra = tokens.next()) {
      double ignored = 0;
      if (!parseDouble(extra, ignored)) {
        builder.fail(ErrorCode::kInvalidInput, where, "not a number: " + quoted(extra));
      }
    }
    builder.addVertex(xyz[0], xyz[1], xyz[2], where);
  }
  if (declared >= 0 && builder.numVertices() != static_cast<std::uint64_t>(declared)) {
    builder.fail(ErrorCode::kInvalidInput, Where::line(lines.lineNo()),
                 "declares " + std::to_string(declared) + " points but holds " +
                     std::to_string(builder.numVertices()));
  }
  return builder.finish(MeshFormat::kXyz);
}

std::string writeXyz(const Mesh& mesh) {
  std::string out;
  out.reserve(mesh.vertices.size() * 60);
  for (const Vec3& v : mesh.vertices) {
    for (int k = 0; k < 3; ++k) {
      if (k) out += ' ';
      appendDouble(out, v[k]);
    }
    out += '\n';
  }
  return out;
}

}  // namespace heatgeo::core::detail
