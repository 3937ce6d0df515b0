// Shared machinery of the mesh readers (io_*.cpp): error formatting, number
// parsing, a line cursor for the text formats, and the MeshBuilder that every
// reader feeds, so the checks every format needs (finite coordinates, index
// range, limits, dropping faces with repeated vertices, fan triangulation)
// live in one place.
#pragma once

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "heatgeo/error.h"
#include "heatgeo/io.h"
#include "heatgeo/mesh.h"

namespace heatgeo::core::detail {

// Where an error happened: a 1-based line of a text format, a byte offset of a
// binary one, or (JSON) nothing more than the element named in the message.
struct Where {
  enum class Kind { kNone, kLine, kByte } kind = Kind::kNone;
  std::uint64_t at = 0;

  static Where line(std::uint64_t n) { return {Kind::kLine, n}; }
  static Where byte(std::uint64_t n) { return {Kind::kByte, n}; }
};

// "OFF line 12: ..." / "PLY byte 1024: ..." / "JSON: ...".
std::string locate(std::string_view format, Where where, std::string_view message);

[[noreturn]] void fail(ErrorCode code, std::string_view format, Where where,
                       std::string_view message);

// Throws kTooLarge / kInvalidInput when `declared` records of at least
// `min_record_bytes` each cannot fit in `remaining` bytes or exceed `limit`.
// Called before anything is reserved, so no declared count allocates more than
// the input can hold.
void checkDeclaredCount(std::string_view format, Where where, std::string_view what,
                        std::uint64_t declared, std::uint64_t limit, std::uint64_t remaining,
                        std::uint64_t min_record_bytes);

// A token for an error message, in quotes, cut after 32 characters.
std::string quoted(std::string_view token);

// from_chars wrappers. A leading '+' is accepted (from_chars rejects it).
// Return false on anything but a complete, in-range number.
bool parseDouble(std::string_view token, double& out);
bool parseInt(std::string_view token, std::int64_t& out);

inline bool isSpace(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}

// Splits the current line into whitespace-separated tokens, lazily.
class Tokens {
 public:
  explicit Tokens(std::string_view line) : rest_(line) {}
  // Next token, or empty when the line is exhausted.
  std::string_view next() {
    std::size_t i = 0;
    while (i < rest_.size() && isSpace(rest_[i])) ++i;
    std::size_t j = i;
    while (j < rest_.size() && !isSpace(rest_[j])) ++j;
    std::string_view token = rest_.substr(i, j - i);
    rest_.remove_prefix(j);
    return token;
  }
  bool empty() const {
    for (char c : rest_)
      if (!isSpace(c)) return false;
    return true;
  }
  std::string_view rest() const { return rest_; }

 private:
  std::string_view rest_;
};

// Walks a text buffer line by line, counting lines (1-based), stripping a
// trailing '\r' and, when `comment` is set, everything from that character on.
class LineCursor {
 public:
  explicit LineCursor(std::string_view text, char comment = '\0')
      : text_(text), comment_(comment) {}

  // The next line, or false at the end of the input.
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    const char* begin = text_.data() + pos_;
    const void* nl = std::memchr(begin, '\n', text_.size() - pos_);
    std::size_t len =
        nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - begin) : text_.size() - pos_;
    line_start_ = pos_;
    pos_ += len + (nl ? 1 : 0);
    ++line_no_;
    line = std::string_view(begin, len);
    if (comment_ != '\0') {
      if (const void* c = std::memchr(line.data(), comment_, line.size()))
        line = line.substr(0, static_cast<std::size_t>(static_cast<const char*>(c) - line.data()));
    }
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return true;
  }

  // The next line that holds anything but whitespace (and comments).
  bool nextNonBlank(std::string_view& line) {
    while (next(line)) {
      if (!Tokens(line).empty()) return true;
    }
    return false;
  }

  std::uint64_t lineNo() const { return line_no_; }
  std::uint64_t remainingBytes() const { return text_.size() - pos_; }

 private:
  std::string_view text_;
  char comment_;
  std::size_t pos_ = 0;
  std::size_t line_start_ = 0;
  std::uint64_t line_no_ = 0;
};

// Whitespace-separated tokens across lines, counting lines (for the PLY ascii
// body and ascii STL, where records need not follow line breaks).
class AsciiTokens {
 public:
  AsciiTokens(std::string_view text, std::uint64_t first_line) : text_(text), line_(first_line) {}
  // The next token, or empty at the end of the input.
  std::string_view next() {
    while (pos_ < text_.size() && (isSpace(text_[pos_]) || text_[pos_] == '\n')) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
    std::size_t begin = pos_;
    while (pos_ < text_.size() && !isSpace(text_[pos_]) && text_[pos_] != '\n') ++pos_;
    return text_.substr(begin, pos_ - begin);
  }
  // Skips the rest of the current line (a name after "solid").
  void skipLine() {
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
  }
  std::uint64_t line() const { return line_; }
  std::uint64_t remaining() const { return text_.size() - pos_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::uint64_t line_;
};

// Accumulates vertices and polygons with every check the formats share.
class MeshBuilder {
 public:
  // Vertex indices are 32-bit, so max_vertices is clamped to what they can address.
  MeshBuilder(std::string_view format, const ReadLimits& limits)
      : format_(format), limits_(limits) {
    limits_.max_vertices = std::min<std::uint64_t>(limits_.max_vertices, 0xFFFFFFFFu);
  }

  std::string_view format() const { return format_; }
  const ReadLimits& limits() const { return limits_; }
  std::size_t numVertices() const { return mesh_.vertices.size(); }
  std::size_t numFaces() const { return mesh_.faces.size(); }
  const std::vector<Vec3>& vertices() const { return mesh_.vertices; }

  // Reserve at most what the input was shown to hold (callers check first).
  void reserve(std::uint64_t vertices, std::uint64_t faces);

  // Throws kInvalidMesh on NaN/Inf, kTooLarge past max_vertices.
  void addVertex(double x, double y, double z, Where where) {
    if (!(std::isfinite(x) && std::isfinite(y) && std::isfinite(z))) nonFinite(where);
    if (mesh_.vertices.size() >= limits_.max_vertices) tooManyVertices(where);
    mesh_.vertices.push_back({x, y, z});
  }

  // A polygon of `n` indices, already 0-based. `face` is the face's ordinal in
  // the file (for messages); `num_vertices` the count indices must be below
  // (the declared count, or the count so far). Out-of-range or negative
  // indices throw kInvalidMesh. Repeated consecutive vertices are collapsed;
  // fewer than 3 distinct vertices drop the face (counted); more than 3 are
  // fan-triangulated (counted), and fan triangles that repeat a vertex are
  // dropped as well.
  void addPolygon(const std::int64_t* indices, std::size_t n, std::uint64_t face,
                  std::uint64_t num_vertices, Where where);

  // The common case of addPolygon, without the scratch copy.
  void addTriangle(std::int64_t a, std::int64_t b, std::int64_t c, std::uint64_t face,
                   std::uint64_t num_vertices, Where where) {
    for (std::int64_t v : {a, b, c})
      if (v < 0 || static_cast<std::uint64_t>(v) >= num_vertices)
        badIndex(v, face, num_vertices, where);
    addCheckedTriangle(static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b),
                       static_cast<std::uint32_t>(c), where);
  }

  // Adds a face without range checks (the caller has checked, e.g. STL
  // welding produced the indices itself). Still drops repeated vertices.
  void addCheckedTriangle(std::uint32_t a, std::uint32_t b, std::uint32_t c, Where where) {
    if (a == b || b == c || a == c) {
      ++stats_.dropped_faces;
      return;
    }
    pushFace(a, b, c, where);
  }

  ReadStats& stats() { return stats_; }

  // Throws kInvalidMesh when no face survived (unless the input had no faces
  // to drop, point clouds are allowed and it has at least 3 points); else
  // hands the mesh over.
  ReadResult finish(MeshFormat format);

  [[noreturn]] void fail(ErrorCode code, Where where, std::string_view message) const {
    detail::fail(code, format_, where, message);
  }

 private:
  void pushFace(std::uint32_t a, std::uint32_t b, std::uint32_t c, Where where) {
    if (mesh_.faces.size() >= limits_.max_faces) tooManyFaces(where);
    mesh_.faces.push_back({a, b, c});
  }
  [[noreturn]] void nonFinite(Where where) const;
  [[noreturn]] void tooManyVertices(Where where) const;
  [[noreturn]] void tooManyFaces(Where where) const;
  [[noreturn]] void badIndex(std::int64_t index, std::uint64_t face, std::uint64_t num_vertices,
                             Where where) const;

  std::string_view format_;
  ReadLimits limits_;
  Mesh mesh_;
  ReadStats stats_;
  std::vector<std::uint32_t> scratch_;
};

// Little-endian / big-endian scalar loads from unaligned bytes.
template <typename T>
T loadLE(const unsigned char* p) {
  T value;
  std::memcpy(&value, p, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &value, sizeof(T));
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
    std::memcpy(&value, b, sizeof(T));
  }
  return value;
}

template <typename T>
void storeLE(std::string& out, T value) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &value, sizeof(T));
  if constexpr (std::endian::native == std::endian::big)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  out.append(reinterpret_cast<const char*>(b), sizeof(T));
}

// Shortest round-trip decimal of a double (std::to_chars).
void appendDouble(std::string& out, double value);
void appendUint(std::string& out, std::uint64_t value);

// The per-format entry points behind readMesh / writeMesh.
ReadResult readOff(std::string_view bytes, const ReadLimits& limits);
ReadResult readObj(std::string_view bytes, const ReadLimits& limits);
ReadResult readPly(std::string_view bytes, const ReadLimits& limits);
ReadResult readStl(std::string_view bytes, const ReadLimits& limits);
ReadResult readJson(std::string_view bytes, const ReadLimits& limits);
ReadResult readRaw(std::string_view bytes, const ReadLimits& limits);
ReadResult readXyz(std::string_view bytes, const ReadLimits& limits);

std::string writeOff(const Mesh& mesh);
std::string writeObj(const Mesh& mesh);
std::string writePly(const Mesh& mesh);  // binary little-endian, double positions
std::string writeStl(const Mesh& mesh);  // binary, float32 positions (lossy)
std::string writeJson(const Mesh& mesh);
std::string writeRaw(const Mesh& mesh);  // float64 positions
std::string writeXyz(const Mesh& mesh);  // the vertices only

// Sniffing helpers shared with io.cpp.
bool isOffKeyword(std::string_view token);
bool looksLikeBinaryStl(std::string_view bytes);

}  // namespace heatgeo::core::detail
