// The one entry point of the mesh readers and writers: format names, sniffing,
// dispatch to io_<format>.cpp, and the machinery they share (io_internal.h).
#include "heatgeo/io.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <system_error>

#include "io_internal.h"

namespace heatgeo::core {
namespace detail {

std::string quoted(std::string_view token) {
  std::string out = "'";
  out.append(token.substr(0, 32));
  if (token.size() > 32) out += "...";
  out += "'";
  return out;
}

std::string locate(std::string_view format, Where where, std::string_view message) {
  std::string out(format);
  switch (where.kind) {
    case Where::Kind::kLine:
      out += " line ";
      out += std::to_string(where.at);
      break;
    case Where::Kind::kByte:
      out += " byte offset ";
      out += std::to_string(where.at);
      break;
    case Where::Kind::kNone:
      break;
  }
  out += ": ";
  out += message;
  return out;
}

void fail(ErrorCode code, std::string_view format, Where where, std::string_view message) {
  throw Error(code, locate(format, where, message));
}

void checkDeclaredCount(std::string_view format, Where where, std::string_view what,
                        std::uint64_t declared, std::uint64_t limit, std::uint64_t remaining,
                        std::uint64_t min_record_bytes) {
  if (declared > limit) {
    fail(ErrorCode::kTooLarge, format, where,
         "declares " + std::to_string(declared) + " " + std::string(what) + ", over the limit of " +
             std::to_string(limit));
  }
  // declared * min_record_bytes > remaining, without overflow.
  if (min_record_bytes != 0 && declared > remaining / min_record_bytes) {
    fail(ErrorCode::kInvalidInput, format, where,
         "declares " + std::to_string(declared) + " " + std::string(what) + " but only " +
             std::to_string(remaining) + " bytes remain (truncated file?)");
  }
}

bool parseDouble(std::string_view token, double& out) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  const char* end = token.data() + token.size();
  auto [ptr, ec] = std::from_chars(token.data(), end, out);
  if (ec == std::errc::result_out_of_range) {
    // Over- or underflow: from_chars leaves `out` untouched. Underflow is a
    // legitimate tiny number; overflow would be Inf, which readers reject.
    bool negative = token.front() == '-';
    // Distinguish by the exponent sign: a crude but safe test.
    std::size_t e = token.find_first_of("eE");
    bool tiny = e != std::string_view::npos && e + 1 < token.size() && token[e + 1] == '-';
    out = tiny ? (negative ? -0.0 : 0.0)
               : (negative ? -std::numeric_limits<double>::infinity()
                           : std::numeric_limits<double>::infinity());
    return ptr == end;
  }
  return ec == std::errc() && ptr == end;
}

bool parseInt(std::string_view token, std::int64_t& out) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  const char* end = token.data() + token.size();
  auto [ptr, ec] = std::from_chars(token.data(), end, out);
  return ec == std::errc() && ptr == end;
}

void appendDouble(std::string& out, double value) {
  char buf[32];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, value);
  out.append(buf, ptr);
}

void appendUint(std::string& out, std::uint64_t value) {
  char buf[24];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, value);
  out.append(buf, ptr);
}

void MeshBuilder::reserve(std::uint64_t vertices, std::uint64_t faces) {
  mesh_.vertices.reserve(static_cast<std::size_t>(std::min(vertices, limits_.max_vertices)));
  mesh_.faces.reserve(static_cast<std::size_t>(std::min(faces, limits_.max_faces)));
}

void MeshBuilder::addPolygon(const std::int64_t* indices, std::size_t n, std::uint64_t face,
                             std::uint64_t num_vertices, Where where) {
  if (n == 3) return addTriangle(indices[0], indices[1], indices[2], face, num_vertices, where);
  scratch_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    std::int64_t v = indices[i];
    if (v < 0 || static_cast<std::uint64_t>(v) >= num_vertices)
      badIndex(v, face, num_vertices, where);
    auto u = static_cast<std::uint32_t>(v);
    if (scratch_.empty() || scratch_.back() != u) scratch_.push_back(u);
  }
  while (scratch_.size() > 1 && scratch_.back() == scratch_.front()) scratch_.pop_back();
  if (scratch_.size() < 3) {
    ++stats_.dropped_faces;
    return;
  }
  if (scratch_.size() > 3) ++stats_.polygons_triangulated;
  for (std::size_t i = 1; i + 1 < scratch_.size(); ++i) {
    std::uint32_t a = scratch_[0], b = scratch_[i], c = scratch_[i + 1];
    if (a == b || b == c || a == c) {
      ++stats_.dropped_faces;
      continue;
    }
    pushFace(a, b, c, where);
  }
}

ReadResult MeshBuilder::finish(MeshFormat format) {
  if (mesh_.faces.empty() && limits_.point_clouds && stats_.dropped_faces == 0) {
    if (mesh_.vertices.size() < 3) {
      fail(ErrorCode::kInvalidMesh, Where{},
           "the point cloud has " + std::to_string(mesh_.vertices.size()) +
               " points (at least 3 needed)");
    }
    stats_.format = format;
    return ReadResult{std::move(mesh_), stats_};
  }
  if (mesh_.faces.empty()) {
    std::string message = "the mesh has no faces";
    if (stats_.dropped_faces != 0)
      message += " (" + std::to_string(stats_.dropped_faces) +
                 " dropped for having fewer than 3 distinct vertices)";
    fail(ErrorCode::kInvalidMesh, Where{}, message);
  }
  stats_.format = format;
  return ReadResult{std::move(mesh_), stats_};
}

void MeshBuilder::nonFinite(Where where) const {
  fail(ErrorCode::kInvalidMesh, where,
       "vertex " + std::to_string(mesh_.vertices.size()) + " has a non-finite coordinate");
}

void MeshBuilder::tooManyVertices(Where where) const {
  fail(ErrorCode::kTooLarge, where,
       "more than " + std::to_string(limits_.max_vertices) + " vertices (the limit)");
}

void MeshBuilder::tooManyFaces(Where where) const {
  fail(ErrorCode::kTooLarge, where,
       "more than " + std::to_string(limits_.max_faces) + " faces (the limit)");
}

void MeshBuilder::badIndex(std::int64_t index, std::uint64_t face, std::uint64_t num_vertices,
                           Where where) const {
  fail(ErrorCode::kInvalidMesh, where,
       "face " + std::to_string(face) + " refers to vertex " + std::to_string(index) +
           " but the mesh has " + std::to_string(num_vertices) + " vertices");
}

bool isOffKeyword(std::string_view t) {
  // [ST][C][N][4][n]OFF; 4 and n (other dimensions) are recognised here so the
  // OFF reader can reject them as unsupported rather than as garbage.
  if (t.starts_with("ST")) t.remove_prefix(2);
  if (t.starts_with("C")) t.remove_prefix(1);
  if (t.starts_with("N")) t.remove_prefix(1);
  if (t.starts_with("4")) t.remove_prefix(1);
  if (t.starts_with("n")) t.remove_prefix(1);
  return t == "OFF";
}

bool looksLikeBinaryStl(std::string_view bytes) {
  if (bytes.size() < 84) return false;
  auto n = loadLE<std::uint32_t>(reinterpret_cast<const unsigned char*>(bytes.data()) + 80);
  return std::uint64_t{84} + std::uint64_t{50} * n == bytes.size();
}

}  // namespace detail

namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

bool isObjKeyword(std::string_view t) {
  static constexpr std::string_view kKeywords[] = {"v", "vt", "vn", "vp", "f",      "l",
                                                   "p", "g",  "o",  "s",  "mtllib", "usemtl"};
  return std::find(std::begin(kKeywords), std::end(kKeywords), t) != std::end(kKeywords);
}

}  // namespace

std::optional<MeshFormat> formatFromName(std::string_view name) {
  const std::string n = lower(name);
  if (n == "off") return MeshFormat::kOff;
  if (n == "obj") return MeshFormat::kObj;
  if (n == "ply") return MeshFormat::kPly;
  if (n == "stl") return MeshFormat::kStl;
  if (n == "json") return MeshFormat::kJson;
  if (n == "raw") return MeshFormat::kRaw;
  if (n == "xyz" || n == "pts") return MeshFormat::kXyz;
  return std::nullopt;
}

std::optional<MeshFormat> formatFromExtension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  if (ext.size() < 2) return std::nullopt;
  return formatFromName(std::string_view(ext).substr(1));
}

std::string_view formatName(MeshFormat format) {
  switch (format) {
    case MeshFormat::kAuto:
      return "auto";
    case MeshFormat::kOff:
      return "off";
    case MeshFormat::kObj:
      return "obj";
    case MeshFormat::kPly:
      return "ply";
    case MeshFormat::kStl:
      return "stl";
    case MeshFormat::kJson:
      return "json";
    case MeshFormat::kRaw:
      return "raw";
    case MeshFormat::kXyz:
      return "xyz";
  }
  return "unknown";
}

MeshFormat sniffFormat(std::string_view bytes) {
  if (bytes.starts_with("HGEO")) return MeshFormat::kRaw;
  if (bytes.starts_with("ply\n") || bytes.starts_with("ply\r\n")) return MeshFormat::kPly;
  // Binary STL first: its 80-byte header is free text and may say "solid".
  if (detail::looksLikeBinaryStl(bytes)) return MeshFormat::kStl;

  std::string_view text = bytes;
  if (text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);  // UTF-8 BOM
  std::size_t first = 0;
  while (first < text.size() && (detail::isSpace(text[first]) || text[first] == '\n')) ++first;
  if (first < text.size() && text[first] == '{') return MeshFormat::kJson;
  if (text.substr(first).starts_with("solid")) return MeshFormat::kStl;

  // OFF and OBJ: the first statement after comments and blank lines (look at
  // the first 64 KiB only, so sniffing stays cheap on a huge comment block).
  detail::LineCursor lines(
      text.substr(0, std::min<std::size_t>(text.size(), std::size_t{64} * 1024)), '#');
  std::string_view line;
  if (lines.nextNonBlank(line)) {
    std::string_view token = detail::Tokens(line).next();
    if (detail::isOffKeyword(token)) return MeshFormat::kOff;
    if (isObjKeyword(token)) return MeshFormat::kObj;
    double number = 0;
    if (detail::parseDouble(token, number)) return MeshFormat::kXyz;  // a line of numbers
  }
  throw Error(
      ErrorCode::kUnsupportedFormat,
      "the content matches no mesh format heatgeo reads (off, obj, ply, stl, json, raw, xyz)");
}

ReadResult readMesh(std::string_view bytes, MeshFormat format, const ReadLimits& limits) {
  if (bytes.size() > limits.max_bytes) {
    throw Error(ErrorCode::kTooLarge, "the input has " + std::to_string(bytes.size()) +
                                          " bytes, over the limit of " +
                                          std::to_string(limits.max_bytes));
  }
  if (format == MeshFormat::kAuto) format = sniffFormat(bytes);
  switch (format) {
    case MeshFormat::kOff:
      return detail::readOff(bytes, limits);
    case MeshFormat::kObj:
      return detail::readObj(bytes, limits);
    case MeshFormat::kPly:
      return detail::readPly(bytes, limits);
    case MeshFormat::kStl:
      return detail::readStl(bytes, limits);
    case MeshFormat::kJson:
      return detail::readJson(bytes, limits);
    case MeshFormat::kRaw:
      return detail::readRaw(bytes, limits);
    case MeshFormat::kXyz:
      return detail::readXyz(bytes, limits);
    case MeshFormat::kAuto:
      break;
  }
  throw Error(ErrorCode::kUnsupportedFormat, "unknown mesh format");
}

ReadResult readMeshFile(const std::filesystem::path& path, MeshFormat format,
                        const ReadLimits& limits) {
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw Error(ErrorCode::kIo, "cannot read " + path.string() + ": " + ec.message());
  if (size > limits.max_bytes) {
    throw Error(ErrorCode::kTooLarge, path.string() + " has " + std::to_string(size) +
                                          " bytes, over the limit of " +
                                          std::to_string(limits.max_bytes));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::kIo, "cannot open " + path.string());
  std::string bytes(static_cast<std::size_t>(size), '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(size));
  if (in.gcount() != static_cast<std::streamsize>(size))
    throw Error(ErrorCode::kIo, "short read from " + path.string());

  if (format == MeshFormat::kAuto) {
    // An unknown or missing extension falls back to sniffing.
    format = formatFromExtension(path).value_or(MeshFormat::kAuto);
  }
  return readMesh(bytes, format, limits);
}

std::string writeMesh(const Mesh& mesh, MeshFormat format) {
  switch (format) {
    case MeshFormat::kOff:
      return detail::writeOff(mesh);
    case MeshFormat::kObj:
      return detail::writeObj(mesh);
    case MeshFormat::kPly:
      return detail::writePly(mesh);
    case MeshFormat::kStl:
      return detail::writeStl(mesh);
    case MeshFormat::kJson:
      return detail::writeJson(mesh);
    case MeshFormat::kRaw:
      return detail::writeRaw(mesh);
    case MeshFormat::kXyz:
      return detail::writeXyz(mesh);
    case MeshFormat::kAuto:
      break;
  }
  throw Error(ErrorCode::kUnsupportedFormat, "writeMesh needs a concrete format, not auto");
}

}  // namespace heatgeo::core
