// The binary-capable readers: PLY (ascii and both endiannesses), STL (ascii,
// binary, welding) and the raw buffer, with every error class.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "heatgeo/io.h"
#include "io_test_support.h"

namespace heatgeo::core {
namespace {

using testing::expectReadError;
using testing::expectSameMesh;
using testing::put;
using testing::tetrahedron;

std::string plyHeader(
    std::string_view format, std::size_t nv, std::size_t nf,
    std::string_view vertex_props = "property float x\nproperty float y\nproperty float z\n",
    std::string_view face_props = "property list uchar int vertex_indices\n") {
  std::string h = "ply\nformat ";
  h += format;
  h += " 1.0\ncomment made by hand\nelement vertex " + std::to_string(nv) + "\n";
  h += vertex_props;
  h += "element face " + std::to_string(nf) + "\n";
  h += face_props;
  h += "end_header\n";
  return h;
}

// The tetrahedron as binary PLY with float positions and uchar/int lists.
std::string binaryTetPly(bool big) {
  const Mesh tet = tetrahedron();
  std::string s = plyHeader(big ? "binary_big_endian" : "binary_little_endian", 4, 4);
  for (const Vec3& v : tet.vertices)
    for (double c : v) put(s, static_cast<float>(c), big);
  for (const Triangle& f : tet.faces) {
    put(s, std::uint8_t{3}, big);
    for (std::uint32_t i : f) put(s, static_cast<std::int32_t>(i), big);
  }
  return s;
}

TEST(PlyReader, ReadsAsciiAndBothBinaryEncodings) {
  std::string ascii =
      plyHeader("ascii", 4, 4) + "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  for (const std::string& bytes : {ascii, binaryTetPly(false), binaryTetPly(true)}) {
    ReadResult r = readMesh(bytes, MeshFormat::kPly);
    expectSameMesh(r.mesh, tetrahedron());
    EXPECT_EQ(r.stats.format, MeshFormat::kPly);
  }
}

TEST(PlyReader, SkipsExtraPropertiesListsAndElements) {
  // double x/y/z interleaved with a uchar and a float list; the face element
  // carries a flag before a uint-counted ushort list named vertex_index; an
  // edge element follows.
  std::string s =
      "ply\nformat binary_little_endian 1.0\nobj_info scanner 3\nelement vertex 4\n"
      "property double x\nproperty uchar red\nproperty double y\nproperty double z\n"
      "property list uchar float tex\nelement face 4\nproperty uchar flags\n"
      "property list uint ushort vertex_index\nelement edge 1\nproperty int a\nproperty int b\n"
      "end_header\n";
  const Mesh tet = tetrahedron();
  for (const Vec3& v : tet.vertices) {
    put(s, v[0]);
    put(s, std::uint8_t{200});
    put(s, v[1]);
    put(s, v[2]);
    put(s, std::uint8_t{2});
    put(s, 0.25f);
    put(s, 0.75f);
  }
  for (const Triangle& f : tet.faces) {
    put(s, std::uint8_t{1});
    put(s, std::uint32_t{3});
    for (std::uint32_t i : f) put(s, static_cast<std::uint16_t>(i));
  }
  put(s, std::int32_t{0});
  put(s, std::int32_t{1});
  ReadResult r = readMesh(s, MeshFormat::kPly);
  expectSameMesh(r.mesh, tetrahedron());
}

TEST(PlyReader, AsciiPolygonsAndDroppedFaces) {
  std::string s =
      plyHeader("ascii", 4, 3) + "0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n3 0 0 1\n2 1 2\n";
  ReadResult r = readMesh(s, MeshFormat::kPly);
  ASSERT_EQ(r.mesh.numFaces(), 2u);
  EXPECT_EQ(r.mesh.faces[1], (Triangle{0, 2, 3}));
  EXPECT_EQ(r.stats.polygons_triangulated, 1u);
  EXPECT_EQ(r.stats.dropped_faces, 2u);
}

TEST(PlyReader, FacesMayPrecedeVerticesAndHeadersMayUseCrlf) {
  ReadResult r = readMesh(
      "ply\r\nformat ascii 1.0\r\nelement face 1\r\nproperty list uchar int vertex_indices\r\n"
      "element vertex 3\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\n"
      "end_header\r\n3 2 1 0\r\n0 0 0\r\n1 0 0\r\n0 1 0\r\n",
      MeshFormat::kPly);
  ASSERT_EQ(r.mesh.numVertices(), 3u);
  EXPECT_EQ(r.mesh.vertices[1], (Vec3{1, 0, 0}));
  EXPECT_EQ(r.mesh.faces[0], (Triangle{2, 1, 0}));
}

TEST(PlyReader, RejectsTruncatedAndTrailingBinaryData) {
  std::string tet = binaryTetPly(false);
  expectReadError(std::string_view(tet).substr(0, tet.size() - 3), MeshFormat::kPly,
                  ErrorCode::kInvalidInput, "PLY byte offset");
  expectReadError(tet + "x", MeshFormat::kPly, ErrorCode::kInvalidInput,
                  "1 bytes of trailing data");
  // The header alone: the declared vertices cannot fit.
  std::string header = plyHeader("binary_little_endian", 4, 4);
  expectReadError(header, MeshFormat::kPly, ErrorCode::kInvalidInput,
                  "declares 4 'vertex' records but only 0 bytes remain");
  expectReadError("ply\nformat ascii 1.0\nelement vertex 3\n", MeshFormat::kPly,
                  ErrorCode::kInvalidInput, "no end_header");
  expectReadError(plyHeader("ascii", 3, 1) + "0 0 0\n1 0 0\n0 1 0\n3 0 1\n", MeshFormat::kPly,
                  ErrorCode::kInvalidInput, "truncated in 'face' record 0");
}

TEST(PlyReader, RejectsListsAndCountsTheInputCannotHold) {
  std::string s = plyHeader("binary_little_endian", 3, 1,
                            "property float x\nproperty float y\nproperty float z\n",
                            "property list uint uint vertex_indices\n");
  for (int i = 0; i < 9; ++i) put(s, static_cast<float>(i % 4 == 0));
  put(s, std::uint32_t{0xFFFFFFF0u});
  expectReadError(s, MeshFormat::kPly, ErrorCode::kInvalidInput, "items past the end");
  // A count over the limit is kTooLarge before anything is read.
  expectReadError(plyHeader("binary_little_endian", 4000000000u, 1), MeshFormat::kPly,
                  ErrorCode::kTooLarge, "over the limit");
  std::string neg = plyHeader("binary_little_endian", 3, 1,
                              "property float x\nproperty float y\nproperty float z\n",
                              "property list int int vertex_indices\n");
  for (int i = 0; i < 9; ++i) put(neg, 0.0f);
  put(neg, std::int32_t{-3});
  expectReadError(neg, MeshFormat::kPly, ErrorCode::kInvalidInput, "negative list length");
}

TEST(PlyReader, RejectsBadIndicesAndNonFiniteCoordinates) {
  expectReadError(plyHeader("ascii", 3, 1) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", MeshFormat::kPly,
                  ErrorCode::kInvalidMesh,
                  "PLY line 14: face 0 refers to vertex 3 but the mesh has 3 vertices");
  expectReadError(plyHeader("ascii", 3, 1) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n", MeshFormat::kPly,
                  ErrorCode::kInvalidMesh, "refers to vertex -1");
  std::string s = plyHeader("binary_little_endian", 3, 1);
  put(s, std::numeric_limits<float>::quiet_NaN());
  for (int i = 0; i < 8; ++i) put(s, 0.0f);
  put(s, std::uint8_t{3});
  for (std::int32_t i : {0, 1, 2}) put(s, i);
  expectReadError(s, MeshFormat::kPly, ErrorCode::kInvalidMesh, "non-finite");
  std::string big = plyHeader("binary_big_endian", 3, 1);
  for (int i = 0; i < 9; ++i) put(big, static_cast<float>(i % 4 == 0), true);
  put(big, std::uint8_t{3}, true);
  for (std::int32_t i : {0, 1, 7}) put(big, i, true);
  expectReadError(big, MeshFormat::kPly, ErrorCode::kInvalidMesh,
                  "face 0 refers to vertex 7 but the mesh has 3 vertices");
}

TEST(PlyReader, RejectsMalformedHeaders) {
  expectReadError("plx\n", MeshFormat::kPly, ErrorCode::kInvalidInput, "not 'ply'");
  expectReadError("ply\nformat binary_middle_endian 1.0\nend_header\n", MeshFormat::kPly,
                  ErrorCode::kUnsupportedFormat, "PLY line 2: unknown encoding");
  expectReadError(
      plyHeader("ascii", 3, 1, "property float x\nproperty float y\n") + "0 0\n1 0\n0 1\n3 0 1 2\n",
      MeshFormat::kPly, ErrorCode::kInvalidInput, "lacks x, y or z");
  expectReadError(plyHeader("ascii", 3, 1, "property float x\nproperty float y\nproperty float z\n",
                            "property list uchar float vertex_indices\n"),
                  MeshFormat::kPly, ErrorCode::kInvalidInput, "must be a list of integers");
  expectReadError(plyHeader("ascii", 3, 1, "property quad x\n"), MeshFormat::kPly,
                  ErrorCode::kInvalidInput, "unknown property type");
  expectReadError(plyHeader("ascii", 3, 1) + "0 0 0\n1 0 0\n0 1 0\n300 0 1 2\n", MeshFormat::kPly,
                  ErrorCode::kInvalidInput, "not a valid integer of its type");
  expectReadError(
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n",
      MeshFormat::kPly, ErrorCode::kInvalidMesh, "no faces");
  expectReadError(plyHeader("ascii", 3, 1) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n5\n", MeshFormat::kPly,
                  ErrorCode::kInvalidInput, "after the last element");
}

// ---- STL -------------------------------------------------------------------

std::string binaryStl(const std::vector<std::array<Vec3, 3>>& triangles,
                      std::string_view header = "binary STL by hand") {
  std::string s(header);
  s.resize(80, ' ');
  put(s, static_cast<std::uint32_t>(triangles.size()));
  for (const auto& t : triangles) {
    for (int k = 0; k < 3; ++k) put(s, 0.0f);
    for (const Vec3& p : t)
      for (double c : p) put(s, static_cast<float>(c));
    put(s, std::uint16_t{0});
  }
  return s;
}

std::vector<std::array<Vec3, 3>> tetTriangles() {
  const Mesh tet = tetrahedron();
  std::vector<std::array<Vec3, 3>> out;
  for (const Triangle& f : tet.faces)
    out.push_back({tet.vertices[f[0]], tet.vertices[f[1]], tet.vertices[f[2]]});
  return out;
}

std::string asciiStl(const std::vector<std::array<Vec3, 3>>& triangles) {
  std::string s = "solid tet\n";
  for (const auto& t : triangles) {
    s += "  facet normal 0 0 0\n    outer loop\n";
    for (const Vec3& p : t)
      s += "      vertex " + std::to_string(p[0]) + " " + std::to_string(p[1]) + " " +
           std::to_string(p[2]) + "\n";
    s += "    endloop\n  endfacet\n";
  }
  return s + "endsolid tet\n";
}

// Welding numbers vertices by first appearance: the tetrahedron's corners
// appear as 0, 2, 1, then 3.
void expectWeldedTet(const ReadResult& r) {
  ASSERT_EQ(r.mesh.numVertices(), 4u);
  ASSERT_EQ(r.mesh.numFaces(), 4u);
  EXPECT_EQ(r.stats.welded_vertices, 8u);  // 12 corners, 4 distinct positions
  const Mesh tet = tetrahedron();
  for (std::size_t f = 0; f < 4; ++f)
    for (int k = 0; k < 3; ++k)
      EXPECT_EQ(r.mesh.vertices[r.mesh.faces[f][k]], tet.vertices[tet.faces[f][k]]);
  EXPECT_EQ(r.mesh.faces[0], (Triangle{0, 1, 2}));
  EXPECT_NO_THROW(validateMesh(r.mesh));
}

TEST(StlReader, ReadsBinaryAndWeldsIdenticalCorners) {
  ReadResult r = readMesh(binaryStl(tetTriangles()), MeshFormat::kStl);
  expectWeldedTet(r);
  EXPECT_EQ(r.stats.format, MeshFormat::kStl);
}

TEST(StlReader, BinaryWhoseHeaderSaysSolidIsStillBinary) {
  const std::string s = binaryStl(tetTriangles(), "solid but binary");
  EXPECT_EQ(sniffFormat(s), MeshFormat::kStl);
  expectWeldedTet(readMesh(s, MeshFormat::kStl));
  expectWeldedTet(readMesh(s));
}

TEST(StlReader, ReadsAsciiIncludingSeveralSolids) {
  expectWeldedTet(readMesh(asciiStl(tetTriangles()), MeshFormat::kStl));
  auto tris = tetTriangles();
  std::string two = asciiStl({tris[0], tris[1]}) + asciiStl({tris[2], tris[3]});
  expectWeldedTet(readMesh(two, MeshFormat::kStl));
}

TEST(StlReader, WeldsOnlyBitIdenticalPositions) {
  // -0.0 and 0.0 compare equal but differ in bits: two vertices, not one.
  std::vector<std::array<Vec3, 3>> tris = {{Vec3{0, 0, 0}, Vec3{1, 0, 0}, Vec3{0, 1, 0}},
                                           {Vec3{-0.0, 0, 0}, Vec3{0, 1, 0}, Vec3{1, 0, 0}}};
  ReadResult r = readMesh(binaryStl(tris), MeshFormat::kStl);
  EXPECT_EQ(r.mesh.numVertices(), 4u);
  EXPECT_EQ(r.stats.welded_vertices, 2u);
}

TEST(StlReader, DropsTrianglesWhoseCornersWeldTogether) {
  auto tris = tetTriangles();
  tris.push_back({Vec3{1, 0, 0}, Vec3{1, 0, 0}, Vec3{0, 1, 0}});
  ReadResult r = readMesh(binaryStl(tris), MeshFormat::kStl);
  EXPECT_EQ(r.mesh.numFaces(), 4u);
  EXPECT_EQ(r.stats.dropped_faces, 1u);
  expectReadError(binaryStl({{Vec3{1, 0, 0}, Vec3{1, 0, 0}, Vec3{1, 0, 0}}}), MeshFormat::kStl,
                  ErrorCode::kInvalidMesh, "STL: the mesh has no faces");
}

TEST(StlReader, RejectsTruncatedTrailingAndNonFinite) {
  const std::string s = binaryStl(tetTriangles());
  expectReadError(std::string_view(s).substr(0, s.size() - 7), MeshFormat::kStl,
                  ErrorCode::kInvalidInput, "truncated: declares 4 triangles (284 bytes)");
  expectReadError(s + "xx", MeshFormat::kStl, ErrorCode::kInvalidInput,
                  "STL byte offset 284: 2 bytes of trailing data");
  expectReadError(std::string_view(s).substr(0, 50), MeshFormat::kStl, ErrorCode::kInvalidInput,
                  "84-byte");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  expectReadError(binaryStl({{Vec3{0, 0, 0}, Vec3{nan, 0, 0}, Vec3{0, 1, 0}}}), MeshFormat::kStl,
                  ErrorCode::kInvalidMesh, "STL byte offset 84: triangle 0 has a non-finite");
  expectReadError(binaryStl({}), MeshFormat::kStl, ErrorCode::kInvalidMesh, "no faces");
  ReadLimits limits;
  limits.max_faces = 3;
  expectReadError(s, MeshFormat::kStl, ErrorCode::kTooLarge, "declares 4 triangles", limits);
}

TEST(StlReader, RejectsMalformedAscii) {
  const std::string s = asciiStl(tetTriangles());
  expectReadError(std::string_view(s).substr(0, s.size() / 2), MeshFormat::kStl,
                  ErrorCode::kInvalidInput, "STL line");
  expectReadError("solid x\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\n",
                  MeshFormat::kStl, ErrorCode::kInvalidInput,
                  "STL line 6: expected 'vertex', found 'endloop'");
  expectReadError("solid x\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 q 0\n",
                  MeshFormat::kStl, ErrorCode::kInvalidInput,
                  "STL line 5: facet 0: 'q' is not a number");
  expectReadError(
      "solid x\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 inf 0\n"
      "vertex 0 1 0\nendloop\nendfacet\nendsolid\n",
      MeshFormat::kStl, ErrorCode::kInvalidMesh, "STL line 5: facet 0 has a non-finite");
  expectReadError(s + "garbage\n", MeshFormat::kStl, ErrorCode::kInvalidInput, "after endsolid");
}

// ---- Raw buffer ------------------------------------------------------------

std::string rawHeader(std::uint32_t ptype, std::uint32_t nv, std::uint32_t nf,
                      std::uint32_t version = 1, std::uint32_t itype = 1) {
  std::string s = "HGEO";
  put(s, version);
  put(s, ptype);
  put(s, itype);
  put(s, nv);
  put(s, nf);
  return s;
}

std::string rawTet(bool float32) {
  const Mesh tet = tetrahedron();
  std::string s = rawHeader(float32 ? 1 : 2, 4, 4);
  for (const Vec3& v : tet.vertices)
    for (double c : v) float32 ? put(s, static_cast<float>(c)) : put(s, c);
  for (const Triangle& f : tet.faces)
    for (std::uint32_t i : f) put(s, i);
  return s;
}

TEST(RawReader, ReadsFloat32AndFloat64) {
  for (bool f32 : {true, false}) {
    const std::string s = rawTet(f32);
    EXPECT_EQ(s.size(), 24u + 4 * 3 * (f32 ? 4u : 8u) + 4 * 12u);
    ReadResult r = readMesh(s, MeshFormat::kRaw);
    expectSameMesh(r.mesh, tetrahedron());
    EXPECT_EQ(r.stats.format, MeshFormat::kRaw);
  }
}

TEST(RawReader, RejectsAnySizeButTheExactOne) {
  const std::string s = rawTet(false);
  expectReadError(s + '\0', MeshFormat::kRaw, ErrorCode::kInvalidInput,
                  "raw byte offset 168: 1 bytes of trailing data");
  expectReadError(std::string_view(s).substr(0, s.size() - 1), MeshFormat::kRaw,
                  ErrorCode::kInvalidInput, "truncated");
  expectReadError(std::string_view(s).substr(0, 10), MeshFormat::kRaw, ErrorCode::kInvalidInput,
                  "24-byte header");
  // Counts over the limits: kTooLarge; within them but beyond the bytes: kInvalidInput.
  expectReadError(rawHeader(2, 0xFFFFFFFFu, 1), MeshFormat::kRaw, ErrorCode::kTooLarge,
                  "raw byte offset 16: declares 4294967295 vertices");
  expectReadError(rawHeader(2, 1000, 1000), MeshFormat::kRaw, ErrorCode::kInvalidInput,
                  "truncated");
}

TEST(RawReader, RejectsBadHeadersIndicesAndCoordinates) {
  std::string s = rawTet(false);
  std::string bad_magic = s;
  bad_magic[0] = 'X';
  expectReadError(bad_magic, MeshFormat::kRaw, ErrorCode::kInvalidInput, "magic");
  expectReadError(rawHeader(2, 0, 0, 2), MeshFormat::kRaw, ErrorCode::kUnsupportedFormat,
                  "version 2");
  expectReadError(rawHeader(3, 0, 0), MeshFormat::kRaw, ErrorCode::kUnsupportedFormat,
                  "position type 3");
  expectReadError(rawHeader(2, 0, 0, 1, 2), MeshFormat::kRaw, ErrorCode::kUnsupportedFormat,
                  "index type 2");
  expectReadError(rawHeader(2, 0, 0), MeshFormat::kRaw, ErrorCode::kInvalidMesh, "no faces");
  std::string bad_index = s;
  bad_index[bad_index.size() - 4] = 9;  // the last index of the last face
  expectReadError(bad_index, MeshFormat::kRaw, ErrorCode::kInvalidMesh,
                  "raw byte offset 156: face 3 refers to vertex 9 but the mesh has 4 vertices");
  std::string nan = rawHeader(1, 3, 1);
  for (int i = 0; i < 9; ++i) put(nan, i == 4 ? std::numeric_limits<float>::infinity() : 0.0f);
  for (std::uint32_t i : {0u, 1u, 2u}) put(nan, i);
  expectReadError(nan, MeshFormat::kRaw, ErrorCode::kInvalidMesh, "vertex 1 has a non-finite");
}

}  // namespace
}  // namespace heatgeo::core
