// OFF (Object File Format, as written by Geomview and CGAL): a header keyword
// [ST][C][N]OFF, the counts "nv nf [ne]", nv vertex lines and nf face lines
// "n i0 ... i(n-1)". Values after x y z on a vertex line (normals, colors,
// texture coordinates) and after the indices on a face line (colors) are
// skipped. '#' starts a comment anywhere. One record per line, as every
// writer we know emits, so extra values can be told apart from the next record.
#include <string>

#include "io_internal.h"

namespace heatgeo::core::detail {
namespace {

constexpr std::string_view kFormat = "OFF";

}  // namespace

ReadResult readOff(std::string_view bytes, const ReadLimits& limits) {
  MeshBuilder builder(kFormat, limits);
  LineCursor lines(bytes, '#');
  std::string_view line;

  if (!lines.nextNonBlank(line))
    builder.fail(ErrorCode::kInvalidInput, Where::line(1), "empty input");
  Tokens header(line);
  std::string_view keyword = header.next();
  if (!isOffKeyword(keyword))
    builder.fail(ErrorCode::kInvalidInput, Where::line(lines.lineNo()),
                 "expected the header keyword OFF, found " + quoted(keyword));
  if (keyword.find_first_of("4n") != std::string_view::npos)
    builder.fail(ErrorCode::kUnsupportedFormat, Where::line(lines.lineNo()),
                 "only 3-dimensional OFF is supported, not " + quoted(keyword));

  // The counts may follow the keyword on the same line.
  Tokens counts = header;
  if (counts.empty()) {
    if (!lines.nextNonBlank(line))
      builder.fail(ErrorCode::kInvalidInput, Where::line(lines.lineNo()),
                   "truncated: no vertex and face counts after the header");
    counts = Tokens(line);
  }
  std::int64_t declared[3] = {0, 0, 0};
  int num_counts = 0;
  for (std::string_view t = counts.next(); !t.empty(); t = counts.next()) {
    if (t == "BINARY" && num_counts == 0)
      builder.fail(ErrorCode::kUnsupportedFormat, Where::line(lines.lineNo()),
                   "binary OFF is not supported");
    if (num_counts == 3 || !parseInt(t, declared[num_counts]) || declared[num_counts] < 0)
      builder.fail(ErrorCode::kInvalidInput, Where::line(lines.lineNo()),
                   "expected the counts 'vertices faces [edges]', found " + quoted(t));
    ++num_counts;
  }
  if (num_counts < 2)
    builder.fail(ErrorCode::kInvalidInput, Where::line(lines.lineNo()),
                 "expected the counts 'vertices faces [edges]'");
  const auto nv = static_cast<std::uint64_t>(declared[0]);
  const auto nf = static_cast<std::uint64_t>(declared[1]);
  const Where counts_where = Where::line(lines.lineNo());
  // A vertex line takes at least 6 bytes ("0 0 0\n"), a face line 2 ("0\n");
  // the last line may lack its newline, hence the +1.
  const std::uint64_t remaining = lines.remainingBytes() + 1;
  checkDeclaredCount(kFormat, counts_where, "vertices", nv, builder.limits().max_vertices,
                     remaining, 6);
  checkDeclaredCount(kFormat, counts_where, "faces", nf, builder.limits().max_faces,
                     remaining - nv * 6, 2);
  // Reserve what a triangle per face line would take ("3 0 1 2\n", 8 bytes):
  // faces of 0-2 vertices pass the check above but add nothing.
  builder.reserve(nv, std::min(nf, (remaining - nv * 6) / 8));

  for (std::uint64_t i = 0; i < nv; ++i) {
    if (!lines.nextNonBlank(line))
      builder.fail(
          ErrorCode::kInvalidInput, Where::line(lines.lineNo()),
          "truncated: vertex " + std::to_string(i) + " of " + std::to_string(nv) + " is missing");
    Tokens tokens(line);
    double xyz[3];
    for (double& c : xyz) {
      std::string_view t = tokens.next();
      if (t.empty())
        builder.fail(ErrorCode::kInvalidInput, Where::line(lines.lineNo()),
                     "vertex " + std::to_string(i) + " has fewer than 3 coordinates");
      if (!parseDouble(t, c))
        builder.fail(ErrorCode::kInvalidInput, Where::line(lines.lineNo()),
                     "vertex " + std::to_string(i) + ": " + quoted(t) + " is not a number");
    }
    builder.addVertex(xyz[0], xyz[1], xyz[2], Where::line(lines.lineNo()));
  }

  std::vector<std::int64_t> polygon;
  for (std::uint64_t f = 0; f < nf; ++f) {
    if (!lines.nextNonBlank(line))
      builder.fail(
          ErrorCode::kInvalidInput, Where::line(lines.lineNo()),
          "truncated: face " + std::to_string(f) + " of " + std::to_string(nf) + " is missing");
    const Where where = Where::line(lines.lineNo());
    Tokens tokens(line);
    std::string_view t = tokens.next();
    std::int64_t n = 0;
    if (!parseInt(t, n) || n < 0)
      builder.fail(ErrorCode::kInvalidInput, where,
                   "face " + std::to_string(f) + ": expected a vertex count, found " + quoted(t));
    // Each index takes at least two characters of this line.
    if (static_cast<std::uint64_t>(n) > line.size() / 2)
      builder.fail(ErrorCode::kInvalidInput, where,
                   "face " + std::to_string(f) + " declares " + std::to_string(n) +
                       " vertices but its line is too short to hold them");
    polygon.resize(static_cast<std::size_t>(n));
    for (std::int64_t& v : polygon) {
      t = tokens.next();
      if (t.empty())
        builder.fail(ErrorCode::kInvalidInput, where,
                     "face " + std::to_string(f) + " declares " + std::to_string(n) +
                         " vertices but lists fewer");
      if (!parseInt(t, v))
        builder.fail(ErrorCode::kInvalidInput, where,
                     "face " + std::to_string(f) + ": " + quoted(t) + " is not a vertex index");
    }
    // Whatever follows the indices (a color) is skipped.
    builder.addPolygon(polygon.data(), polygon.size(), f, nv, where);
  }

  if (lines.nextNonBlank(line))
    builder.fail(ErrorCode::kInvalidInput, Where::line(lines.lineNo()),
                 "unexpected content after the last of the " + std::to_string(nf) + " faces");
  return builder.finish(MeshFormat::kOff);
}

std::string writeOff(const Mesh& mesh) {
  std::string out;
  out.reserve(mesh.vertices.size() * 60 + mesh.faces.size() * 24 + 32);
  out += "OFF\n";
  appendUint(out, mesh.vertices.size());
  out += ' ';
  appendUint(out, mesh.faces.size());
  out += " 0\n";
  for (const Vec3& v : mesh.vertices) {
    appendDouble(out, v[0]);
    out += ' ';
    appendDouble(out, v[1]);
    out += ' ';
    appendDouble(out, v[2]);
    out += '\n';
  }
  for (const Triangle& f : mesh.faces) {
    out += "3 ";
    appendUint(out, f[0]);
    out += ' ';
    appendUint(out, f[1]);
    out += ' ';
    appendUint(out, f[2]);
    out += '\n';
  }
  return out;
}

}  // namespace heatgeo::core::detail
