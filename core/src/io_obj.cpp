// Wavefront OBJ, geometry only: "v x y z [w | r g b]" and "f" with the forms
// v, v/vt, v//vn, v/vt/vn and negative (relative) indices. Every other
// statement (vt, vn, g, o, s, usemtl, mtllib, l, p, free-form geometry) is
// skipped; '#' starts a comment. Vertices keep the file's order and
// unreferenced ones are kept, so distances come back indexed as the file.
//
// Our own parser rather than Debian's tinyobjloader: tinyobjloader is not in
// deps/debian-packages.txt, it accepts malformed numbers and short "v" lines
// silently (defaulting to 0), reports no line numbers, and cannot bound what
// it allocates; here every error names its line and the reader is fuzzed.
#include <string>

#include "io_internal.h"

namespace heatgeo::core::detail {
namespace {

constexpr std::string_view kFormat = "OBJ";

bool isKeyword(std::string_view t) {
  for (char c : t) {
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_'))
      return false;
  }
  return !t.empty() && !(t[0] >= '0' && t[0] <= '9');
}

// "v", "v/vt", "v//vn", "v/vt/vn": returns the vertex part, checks the rest.
bool splitCorner(std::string_view token, std::string_view& vertex) {
  std::size_t slash = token.find('/');
  vertex = token.substr(0, slash);
  if (slash == std::string_view::npos) return true;
  std::string_view rest = token.substr(slash + 1);
  // rest is "vt", "vt/vn" or "/vn" with optional parts that must be integers.
  std::size_t second = rest.find('/');
  std::string_view vt = rest.substr(0, second);
  std::int64_t dummy = 0;
  if (!vt.empty() && !parseInt(vt, dummy)) return false;
  if (second == std::string_view::npos) return !vt.empty();
  std::string_view vn = rest.substr(second + 1);
  return !vn.empty() && parseInt(vn, dummy);
}

}  // namespace

ReadResult readObj(std::string_view bytes, const ReadLimits& limits) {
  MeshBuilder builder(kFormat, limits);
  LineCursor lines(bytes, '#');
  std::string_view line;
  std::vector<std::int64_t> polygon;
  std::uint64_t face = 0;
  // A positive index may name a vertex defined further down; check the
  // largest one once all vertices are known.
  std::int64_t max_index = 0;
  std::uint64_t max_index_line = 0, max_index_face = 0;
  const std::uint64_t index_bound = builder.limits().max_vertices;

  while (lines.next(line)) {
    Tokens tokens(line);
    std::string_view keyword = tokens.next();
    if (keyword.empty()) continue;
    const Where where = Where::line(lines.lineNo());
    if (keyword == "v") {
      double xyz[3];
      for (double& c : xyz) {
        std::string_view t = tokens.next();
        if (t.empty())
          builder.fail(ErrorCode::kInvalidInput, where,
                       "vertex " + std::to_string(builder.numVertices() + 1) +
                           " has fewer than 3 coordinates");
        if (!parseDouble(t, c))
          builder.fail(ErrorCode::kInvalidInput, where,
                       "vertex " + std::to_string(builder.numVertices() + 1) + ": " + quoted(t) +
                           " is not a number");
      }
      // A fourth value (w) or three more (a color) are ignored.
      if (!(std::isfinite(xyz[0]) && std::isfinite(xyz[1]) && std::isfinite(xyz[2])))
        builder.fail(
            ErrorCode::kInvalidMesh, where,
            "vertex " + std::to_string(builder.numVertices() + 1) + " has a non-finite coordinate");
      builder.addVertex(xyz[0], xyz[1], xyz[2], where);
    } else if (keyword == "f") {
      polygon.clear();
      const auto defined = static_cast<std::int64_t>(builder.numVertices());
      for (std::string_view t = tokens.next(); !t.empty(); t = tokens.next()) {
        std::string_view vertex;
        std::int64_t index = 0;
        if (!splitCorner(t, vertex) || !parseInt(vertex, index))
          builder.fail(ErrorCode::kInvalidInput, where,
                       "face " + std::to_string(face) + ": " + quoted(t) +
                           " is not a vertex reference (v, v/vt, v//vn or v/vt/vn)");
        if (index == 0)
          builder.fail(
              ErrorCode::kInvalidMesh, where,
              "face " + std::to_string(face) + " refers to vertex 0 (OBJ indices start at 1)");
        if (index < 0) {
          // Relative to the vertices defined so far: -1 is the last one.
          if (index < -defined)
            builder.fail(ErrorCode::kInvalidMesh, where,
                         "face " + std::to_string(face) + " refers to vertex " +
                             std::to_string(index) + " but only " + std::to_string(defined) +
                             " vertices precede it");
          index = defined + index;
        } else {
          if (index > max_index) {
            max_index = index;
            max_index_line = lines.lineNo();
            max_index_face = face;
          }
          if (static_cast<std::uint64_t>(index) > index_bound)
            builder.fail(ErrorCode::kInvalidMesh, where,
                         "face " + std::to_string(face) + " refers to vertex " +
                             std::to_string(index) + ", over the vertex limit");
          index -= 1;
        }
        polygon.push_back(index);
      }
      builder.addPolygon(polygon.data(), polygon.size(), face, index_bound, where);
      ++face;
    } else if (!isKeyword(keyword)) {
      builder.fail(ErrorCode::kInvalidInput, where, "unknown statement " + quoted(keyword));
    }
    // vt, vn, vp, g, o, s, usemtl, mtllib, l, p and free-form statements: skipped.
  }

  if (static_cast<std::uint64_t>(max_index) > builder.numVertices())
    builder.fail(ErrorCode::kInvalidMesh, Where::line(max_index_line),
                 "face " + std::to_string(max_index_face) + " refers to vertex " +
                     std::to_string(max_index) + " but the mesh has " +
                     std::to_string(builder.numVertices()) + " vertices");
  return builder.finish(MeshFormat::kObj);
}

std::string writeObj(const Mesh& mesh) {
  std::string out;
  out.reserve(mesh.vertices.size() * 60 + mesh.faces.size() * 28 + 32);
  out += "# heatgeo\n";
  for (const Vec3& v : mesh.vertices) {
    out += "v ";
    appendDouble(out, v[0]);
    out += ' ';
    appendDouble(out, v[1]);
    out += ' ';
    appendDouble(out, v[2]);
    out += '\n';
  }
  for (const Triangle& f : mesh.faces) {
    out += "f ";
    appendUint(out, std::uint64_t{f[0]} + 1);
    out += ' ';
    appendUint(out, std::uint64_t{f[1]} + 1);
    out += ' ';
    appendUint(out, std::uint64_t{f[2]} + 1);
    out += '\n';
  }
  return out;
}

}  // namespace heatgeo::core::detail
