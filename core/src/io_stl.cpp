// STL, ascii and binary. STL stores each triangle's three corner positions,
// not shared vertices, so corners are welded: corners with bit-identical
// positions become one vertex (no tolerance: a tolerance would merge vertices
// the author kept apart). Vertices are numbered in order of first appearance.
//
// Binary vs ascii: a binary file's 80-byte header is free text and often
// starts with "solid", so the size check 84 + 50·n == file size decides first.
#include <string>

#include "io_internal.h"

namespace heatgeo::core::detail {
namespace {

constexpr std::string_view kFormat = "STL";

// Open-addressing map from a position's bit pattern to its vertex index.
class Welder {
 public:
  explicit Welder(MeshBuilder& builder, std::uint64_t expected_vertices) : builder_(builder) {
    std::size_t capacity = 1024;
    while (capacity < 2 * expected_vertices) capacity *= 2;
    slots_.assign(capacity, 0);
  }

  std::uint32_t index(const Vec3& p, Where where) {
    std::size_t mask = slots_.size() - 1;
    for (std::size_t i = hash(p) & mask;; i = (i + 1) & mask) {
      std::uint32_t slot = slots_[i];
      if (slot == 0) {
        builder_.addVertex(p[0], p[1], p[2], where);
        const auto v = static_cast<std::uint32_t>(builder_.numVertices() - 1);
        slots_[i] = v + 1;
        if (2 * builder_.numVertices() > slots_.size()) grow();
        return v;
      }
      // Bitwise on purpose: -0.0 and 0.0 stay apart (NaN never gets here).
      // NOLINTNEXTLINE(bugprone-suspicious-memory-comparison)
      if (std::memcmp(&builder_.vertices()[slot - 1], &p, sizeof(Vec3)) == 0) {
        ++builder_.stats().welded_vertices;
        return slot - 1;
      }
    }
  }

 private:
  static std::size_t hash(const Vec3& p) {
    std::uint64_t h = 0x9E3779B97F4A7C15ull;
    for (double c : p) {
      std::uint64_t bits;
      std::memcpy(&bits, &c, sizeof bits);
      h ^= bits + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
      h *= 0xFF51AFD7ED558CCDull;
      h ^= h >> 33;
    }
    return static_cast<std::size_t>(h);
  }

  void grow() {
    std::vector<std::uint32_t> old = std::move(slots_);
    slots_.assign(old.size() * 2, 0);
    std::size_t mask = slots_.size() - 1;
    for (std::uint32_t slot : old) {
      if (slot == 0) continue;
      std::size_t i = hash(builder_.vertices()[slot - 1]) & mask;
      while (slots_[i] != 0) i = (i + 1) & mask;
      slots_[i] = slot;
    }
  }

  MeshBuilder& builder_;
  std::vector<std::uint32_t> slots_;
};

void readBinary(std::string_view bytes, MeshBuilder& builder) {
  if (bytes.size() < 84)
    builder.fail(ErrorCode::kInvalidInput, Where::byte(bytes.size()),
                 "truncated: shorter than the 84-byte binary header");
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  const std::uint64_t n = loadLE<std::uint32_t>(data + 80);
  if (n > builder.limits().max_faces)
    builder.fail(ErrorCode::kTooLarge, Where::byte(80),
                 "declares " + std::to_string(n) + " triangles, over the limit of " +
                     std::to_string(builder.limits().max_faces));
  const std::uint64_t expected = 84 + 50 * n;
  if (bytes.size() < expected)
    builder.fail(ErrorCode::kInvalidInput, Where::byte(bytes.size()),
                 "truncated: declares " + std::to_string(n) + " triangles (" +
                     std::to_string(expected) + " bytes) but the input has " +
                     std::to_string(bytes.size()) + " bytes");
  if (bytes.size() > expected)
    builder.fail(ErrorCode::kInvalidInput, Where::byte(expected),
                 std::to_string(bytes.size() - expected) + " bytes of trailing data after " +
                     std::to_string(n) + " triangles");
  builder.reserve(n / 2 + 3, n);
  Welder welder(builder, n / 2 + 3);
  for (std::uint64_t t = 0; t < n; ++t) {
    const std::size_t offset = 84 + 50 * t;
    std::uint32_t corner[3];
    for (std::size_t k = 0; k < 3; ++k) {
      const unsigned char* p = data + offset + 12 + 12 * k;
      const Vec3 pos{loadLE<float>(p), loadLE<float>(p + 4), loadLE<float>(p + 8)};
      if (!(std::isfinite(pos[0]) && std::isfinite(pos[1]) && std::isfinite(pos[2])))
        builder.fail(ErrorCode::kInvalidMesh, Where::byte(offset),
                     "triangle " + std::to_string(t) + " has a non-finite coordinate");
      corner[k] = welder.index(pos, Where::byte(offset));
    }
    builder.addCheckedTriangle(corner[0], corner[1], corner[2], Where::byte(offset));
  }
}

void readAscii(std::string_view bytes, MeshBuilder& builder) {
  AsciiTokens tokens(bytes, 1);
  Welder welder(builder, 0);
  std::uint64_t facet = 0;
  auto expect = [&](std::string_view word) {
    std::string_view t = tokens.next();
    if (t != word)
      builder.fail(ErrorCode::kInvalidInput, Where::line(tokens.line()),
                   t.empty() ? "truncated: expected '" + std::string(word) + "'"
                             : "expected '" + std::string(word) + "', found " + quoted(t));
  };
  auto number = [&]() {
    std::string_view t = tokens.next();
    double v = 0;
    if (!parseDouble(t, v))
      builder.fail(ErrorCode::kInvalidInput, Where::line(tokens.line()),
                   "facet " + std::to_string(facet) + ": " + quoted(t) + " is not a number");
    return v;
  };

  std::string_view t = tokens.next();
  if (t != "solid")
    builder.fail(ErrorCode::kInvalidInput, Where::line(tokens.line()), "expected 'solid'");
  tokens.skipLine();  // the solid's name
  for (;;) {
    t = tokens.next();
    if (t == "facet") {
      const Where where = Where::line(tokens.line());
      expect("normal");
      for (int k = 0; k < 3; ++k) number();  // recomputed from the corners anyway
      expect("outer");
      expect("loop");
      std::uint32_t corner[3];
      for (std::uint32_t& c : corner) {
        expect("vertex");
        const Where at = Where::line(tokens.line());
        const double x = number(), y = number(), z = number();
        if (!(std::isfinite(x) && std::isfinite(y) && std::isfinite(z)))
          builder.fail(ErrorCode::kInvalidMesh, at,
                       "facet " + std::to_string(facet) + " has a non-finite coordinate");
        c = welder.index(Vec3{x, y, z}, at);
      }
      expect("endloop");
      expect("endfacet");
      builder.addCheckedTriangle(corner[0], corner[1], corner[2], where);
      ++facet;
    } else if (t == "endsolid") {
      tokens.skipLine();
      t = tokens.next();
      if (t.empty()) break;
      if (t != "solid")  // several solids in one file are read as one mesh
        builder.fail(ErrorCode::kInvalidInput, Where::line(tokens.line()),
                     "unexpected " + quoted(t) + " after endsolid");
      tokens.skipLine();
    } else if (t.empty()) {
      builder.fail(ErrorCode::kInvalidInput, Where::line(tokens.line()), "truncated: no endsolid");
    } else {
      builder.fail(ErrorCode::kInvalidInput, Where::line(tokens.line()),
                   "expected 'facet' or 'endsolid', found " + quoted(t));
    }
  }
}

}  // namespace

ReadResult readStl(std::string_view bytes, const ReadLimits& limits) {
  MeshBuilder builder(kFormat, limits);
  std::size_t first = 0;
  while (first < bytes.size() && (isSpace(bytes[first]) || bytes[first] == '\n')) ++first;
  // Ascii only when the size cannot be binary and the text starts as ascii does.
  if (!looksLikeBinaryStl(bytes) && bytes.substr(first).starts_with("solid"))
    readAscii(bytes, builder);
  else
    readBinary(bytes, builder);
  return builder.finish(MeshFormat::kStl);
}

std::string writeStl(const Mesh& mesh) {
  // STL stores float32: a coordinate beyond its range would be written as Inf
  // and make a file no reader (ours included) accepts. Found by fuzz_stl.
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    for (double c : mesh.vertices[v]) {
      if (!(std::abs(c) <= static_cast<double>(std::numeric_limits<float>::max())))
        throw Error(ErrorCode::kInvalidMesh, "STL stores float32: vertex " + std::to_string(v) +
                                                 " has coordinate " + std::to_string(c) +
                                                 ", beyond its range");
    }
  }
  std::string out(80, ' ');
  out.replace(0, 20, "binary STL (heatgeo)");
  storeLE(out, static_cast<std::uint32_t>(mesh.faces.size()));
  out.reserve(out.size() + 50 * mesh.faces.size());
  for (const Triangle& f : mesh.faces) {
    const Vec3& a = mesh.vertices[f[0]];
    const Vec3& b = mesh.vertices[f[1]];
    const Vec3& c = mesh.vertices[f[2]];
    const Vec3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    Vec3 nrm{u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    const double len = std::sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]);
    for (double& x : nrm) x = len > 0 ? x / len : 0;
    for (double x : nrm) storeLE(out, static_cast<float>(x));
    for (const Vec3* p : {&a, &b, &c})
      for (double x : *p) storeLE(out, static_cast<float>(x));
    storeLE(out, std::uint16_t{0});
  }
  return out;
}

}  // namespace heatgeo::core::detail
