// OFF and OBJ readers: the accepted dialects, dropped and split faces, and
// every error class with its location.
#include <gtest/gtest.h>

#include "heatgeo/io.h"
#include "io_test_support.h"

namespace heatgeo::core {
namespace {

using testing::expectReadError;
using testing::expectSameMesh;
using testing::tetrahedron;

constexpr std::string_view kTetOff =
    "OFF\n4 4 6\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";

TEST(OffReader, ReadsATetrahedron) {
  ReadResult r = readMesh(kTetOff, MeshFormat::kOff);
  expectSameMesh(r.mesh, tetrahedron());
  EXPECT_EQ(r.stats.format, MeshFormat::kOff);
  EXPECT_EQ(r.stats.dropped_faces, 0u);
  EXPECT_EQ(r.stats.polygons_triangulated, 0u);
  EXPECT_NO_THROW(validateMesh(r.mesh));
}

TEST(OffReader, SkipsCommentsBlankLinesAndColors) {
  const std::string_view text =
      "# leading comment\n\nCOFF\n# counts next\n3 1 0\n\n"
      "0 0 0 255 0 0 255\n1.5 0 0 0 255 0 255 # trailing comment\n0 -2.5e1 0 0 0 255 255\n"
      "3 0 1 2 1.0 0.5 0.5\n\n# end\n";
  ReadResult r = readMesh(text, MeshFormat::kOff);
  ASSERT_EQ(r.mesh.numVertices(), 3u);
  EXPECT_EQ(r.mesh.vertices[1], (Vec3{1.5, 0, 0}));
  EXPECT_EQ(r.mesh.vertices[2], (Vec3{0, -25, 0}));
  ASSERT_EQ(r.mesh.numFaces(), 1u);
  EXPECT_EQ(r.mesh.faces[0], (Triangle{0, 1, 2}));
}

TEST(OffReader, AcceptsNoffCnoffAndCountsOnTheHeaderLine) {
  for (std::string_view keyword : {"NOFF", "CNOFF", "STOFF"}) {
    std::string text(keyword);
    text += " 3 1 0\n0 0 0 0 0 1 1 1 1 1\n1 0 0 0 0 1 1 1 1 1\n0 1 0 0 0 1 1 1 1 1\n3 0 1 2\n";
    ReadResult r = readMesh(text, MeshFormat::kOff);
    EXPECT_EQ(r.mesh.numVertices(), 3u) << keyword;
    EXPECT_EQ(r.mesh.numFaces(), 1u) << keyword;
  }
  // CRLF line ends and a missing final newline.
  ReadResult r = readMesh("OFF\r\n3 1\r\n0 0 0\r\n1 0 0\r\n0 1 0\r\n3 2 1 0", MeshFormat::kOff);
  EXPECT_EQ(r.mesh.faces[0], (Triangle{2, 1, 0}));
}

TEST(OffReader, FanTriangulatesPolygons) {
  const std::string_view text = "OFF\n5 1 0\n0 0 0\n1 0 0\n2 1 0\n1 2 0\n0 1 0\n5 0 1 2 3 4\n";
  ReadResult r = readMesh(text, MeshFormat::kOff);
  ASSERT_EQ(r.mesh.numFaces(), 3u);
  EXPECT_EQ(r.mesh.faces[0], (Triangle{0, 1, 2}));
  EXPECT_EQ(r.mesh.faces[1], (Triangle{0, 2, 3}));
  EXPECT_EQ(r.mesh.faces[2], (Triangle{0, 3, 4}));
  EXPECT_EQ(r.stats.polygons_triangulated, 1u);
}

TEST(OffReader, DropsFacesWithFewerThanThreeDistinctVertices) {
  const std::string_view text =
      "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n"
      "3 0 0 1\n"      // repeated vertex: dropped
      "2 0 1\n"        // a segment: dropped
      "5 0 1 1 3 2\n"  // repeated consecutive vertex: a quad 0 1 3 2
      "3 0 1 2\n";
  ReadResult r = readMesh(text, MeshFormat::kOff);
  EXPECT_EQ(r.stats.dropped_faces, 2u);
  EXPECT_EQ(r.stats.polygons_triangulated, 1u);
  ASSERT_EQ(r.mesh.numFaces(), 3u);
  EXPECT_EQ(r.mesh.faces[0], (Triangle{0, 1, 3}));
  EXPECT_EQ(r.mesh.faces[1], (Triangle{0, 3, 2}));
  EXPECT_EQ(r.mesh.faces[2], (Triangle{0, 1, 2}));
  EXPECT_NO_THROW(validateMesh(r.mesh));
}

TEST(OffReader, RejectsOutOfRangeAndNegativeIndicesNamingTheLine) {
  expectReadError("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n", MeshFormat::kOff,
                  ErrorCode::kInvalidMesh,
                  "OFF line 6: face 0 refers to vertex 9 but the mesh has 3 vertices");
  expectReadError("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", MeshFormat::kOff,
                  ErrorCode::kInvalidMesh, "OFF line 6: face 0 refers to vertex -1");
  // An index past 2^32 must not wrap around to a valid one.
  expectReadError("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 4294967296\n", MeshFormat::kOff,
                  ErrorCode::kInvalidMesh, "refers to vertex 4294967296");
  expectReadError("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 99999999999999999999\n", MeshFormat::kOff,
                  ErrorCode::kInvalidInput, "not a vertex index");
}

TEST(OffReader, RejectsNonFiniteCoordinates) {
  expectReadError("OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n", MeshFormat::kOff,
                  ErrorCode::kInvalidMesh, "OFF line 4: vertex 1 has a non-finite coordinate");
  expectReadError("OFF\n3 1 0\n0 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n", MeshFormat::kOff,
                  ErrorCode::kInvalidMesh, "non-finite");
  expectReadError("OFF\n3 1 0\n0 0 0\n1 1e999 0\n0 1 0\n3 0 1 2\n", MeshFormat::kOff,
                  ErrorCode::kInvalidMesh, "non-finite");
}

TEST(OffReader, RejectsTruncatedAndMalformedInput) {
  expectReadError("OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", MeshFormat::kOff,
                  ErrorCode::kInvalidInput, "face 1 of 2 is missing");
  expectReadError("OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n", MeshFormat::kOff,
                  ErrorCode::kInvalidInput, "OFF line 4: vertex 1 has fewer than 3 coordinates");
  expectReadError("OFF\n3 1 0\n0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n", MeshFormat::kOff,
                  ErrorCode::kInvalidInput, "OFF line 4: vertex 1: 'x' is not a number");
  expectReadError("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 22\n", MeshFormat::kOff,
                  ErrorCode::kInvalidInput, "declares 4 vertices but lists fewer");
  expectReadError("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n", MeshFormat::kOff,
                  ErrorCode::kInvalidInput, "OFF line 7: unexpected content after the last");
  expectReadError("OFF\n-3 1 0\n", MeshFormat::kOff, ErrorCode::kInvalidInput, "counts");
  expectReadError("OFF\n", MeshFormat::kOff, ErrorCode::kInvalidInput, "no vertex and face counts");
  expectReadError("OFX\n3 1 0\n", MeshFormat::kOff, ErrorCode::kInvalidInput, "header keyword");
  expectReadError("", MeshFormat::kOff, ErrorCode::kInvalidInput, "empty");
}

TEST(OffReader, ChecksDeclaredCountsBeforeAllocating) {
  // Over the limit: kTooLarge; under it but more than the bytes can hold: kInvalidInput.
  expectReadError("OFF\n999999999999 1 0\n0 0 0\n", MeshFormat::kOff, ErrorCode::kTooLarge,
                  "OFF line 2: declares 999999999999 vertices");
  expectReadError("OFF\n1000000 1 0\n0 0 0\n", MeshFormat::kOff, ErrorCode::kInvalidInput,
                  "declares 1000000 vertices but only");
  expectReadError("OFF\n3 40000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", MeshFormat::kOff,
                  ErrorCode::kInvalidInput, "declares 40000000 faces but only");
  expectReadError("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4000000000 0 1 2\n", MeshFormat::kOff,
                  ErrorCode::kInvalidInput, "too short");
}

TEST(OffReader, EnforcesReadLimits) {
  ReadLimits limits;
  limits.max_vertices = 3;
  expectReadError(kTetOff, MeshFormat::kOff, ErrorCode::kTooLarge, "over the limit of 3", limits);
  limits = {};
  limits.max_faces = 3;
  expectReadError(kTetOff, MeshFormat::kOff, ErrorCode::kTooLarge, "faces, over the limit of 3",
                  limits);
  limits = {};
  limits.max_bytes = 10;
  expectReadError(kTetOff, MeshFormat::kOff, ErrorCode::kTooLarge, "over the limit of 10", limits);
}

TEST(OffReader, RejectsEmptyMeshesAndOtherDimensions) {
  expectReadError("OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", MeshFormat::kOff, ErrorCode::kInvalidMesh,
                  "OFF: the mesh has no faces");
  expectReadError("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 1\n", MeshFormat::kOff,
                  ErrorCode::kInvalidMesh, "1 dropped");
  expectReadError("4OFF\n1 0 0\n0 0 0 0\n", MeshFormat::kOff, ErrorCode::kUnsupportedFormat,
                  "3-dimensional");
  expectReadError("OFF BINARY\n", MeshFormat::kOff, ErrorCode::kUnsupportedFormat, "binary");
}

// ---- OBJ -------------------------------------------------------------------

TEST(ObjReader, ReadsEveryFaceFormAndIgnoresTheRest) {
  const std::string_view text =
      "# a comment\nmtllib a.mtl\no thing\ng group\n"
      "v 0 0 0 1\n"        // w is ignored
      "v 1 0 0 1 0.5 0\n"  // a color is ignored
      "v 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvn 0 0 1\nusemtl red\ns off\n"
      "f 1/1 2/2 3/1\n"
      "f 1//1 3//1 4//1\n"
      "f 1/1/1 2/2/1 3/1/1 4/1/1\n"
      "f -4 -3 -2\n"
      "l 1 2\n";
  ReadResult r = readMesh(text, MeshFormat::kObj);
  ASSERT_EQ(r.mesh.numVertices(), 4u);
  EXPECT_EQ(r.mesh.vertices[0], (Vec3{0, 0, 0}));
  EXPECT_EQ(r.mesh.vertices[1], (Vec3{1, 0, 0}));
  ASSERT_EQ(r.mesh.numFaces(), 5u);
  EXPECT_EQ(r.mesh.faces[0], (Triangle{0, 1, 2}));
  EXPECT_EQ(r.mesh.faces[1], (Triangle{0, 2, 3}));
  EXPECT_EQ(r.mesh.faces[2], (Triangle{0, 1, 2}));
  EXPECT_EQ(r.mesh.faces[3], (Triangle{0, 2, 3}));
  EXPECT_EQ(r.mesh.faces[4], (Triangle{0, 1, 2}));
  EXPECT_EQ(r.stats.polygons_triangulated, 1u);
  EXPECT_EQ(r.stats.format, MeshFormat::kObj);
}

TEST(ObjReader, NegativeIndicesAreRelativeToTheVerticesSoFar) {
  ReadResult r =
      readMesh("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 5 5 5\nf -4 -3 -1\n", MeshFormat::kObj);
  ASSERT_EQ(r.mesh.numFaces(), 2u);
  EXPECT_EQ(r.mesh.faces[0], (Triangle{0, 1, 2}));
  EXPECT_EQ(r.mesh.faces[1], (Triangle{0, 1, 3}));
}

TEST(ObjReader, KeepsVertexOrderAndUnreferencedVertices) {
  ReadResult r =
      readMesh("v 9 9 9\nv 0 0 0\nv 1 0 0\nv 7 7 7\nv 0 1 0\nf 2 3 5\n", MeshFormat::kObj);
  ASSERT_EQ(r.mesh.numVertices(), 5u);
  EXPECT_EQ(r.mesh.vertices[0], (Vec3{9, 9, 9}));
  EXPECT_EQ(r.mesh.vertices[3], (Vec3{7, 7, 7}));
  EXPECT_EQ(r.mesh.faces[0], (Triangle{1, 2, 4}));
  EXPECT_NO_THROW(validateMesh(r.mesh));
}

TEST(ObjReader, AcceptsFacesBeforeTheirVertices) {
  ReadResult r = readMesh("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n", MeshFormat::kObj);
  EXPECT_EQ(r.mesh.faces[0], (Triangle{0, 1, 2}));
}

TEST(ObjReader, RejectsBadIndices) {
  expectReadError("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", MeshFormat::kObj, ErrorCode::kInvalidMesh,
                  "OBJ line 4: face 0 refers to vertex 4 but the mesh has 3 vertices");
  expectReadError("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", MeshFormat::kObj, ErrorCode::kInvalidMesh,
                  "OBJ line 4: face 0 refers to vertex 0");
  expectReadError("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n", MeshFormat::kObj,
                  ErrorCode::kInvalidMesh, "only 3 vertices precede it");
  expectReadError("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4294967299\n", MeshFormat::kObj,
                  ErrorCode::kInvalidMesh, "4294967299");
}

TEST(ObjReader, RejectsMalformedStatements) {
  expectReadError("v 0 0 x\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", MeshFormat::kObj,
                  ErrorCode::kInvalidInput, "OBJ line 1: vertex 1: 'x' is not a number");
  expectReadError("v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", MeshFormat::kObj, ErrorCode::kInvalidInput,
                  "fewer than 3 coordinates");
  expectReadError("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2/a 3\n", MeshFormat::kObj,
                  ErrorCode::kInvalidInput, "OBJ line 4: face 0: '2/a' is not a vertex reference");
  expectReadError("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3/\n", MeshFormat::kObj,
                  ErrorCode::kInvalidInput, "not a vertex reference");
  expectReadError("v 0 0 0\n%%%\n", MeshFormat::kObj, ErrorCode::kInvalidInput,
                  "OBJ line 2: unknown statement");
}

TEST(ObjReader, RejectsNonFiniteEmptyAndOverLimit) {
  expectReadError("v 0 0 0\nv 1e999 0 0\nv 0 1 0\nf 1 2 3\n", MeshFormat::kObj,
                  ErrorCode::kInvalidMesh, "OBJ line 2: vertex 2 has a non-finite coordinate");
  expectReadError("v 0 0 0\nv 1 0 0\nv 0 1 0\n", MeshFormat::kObj, ErrorCode::kInvalidMesh,
                  "no faces");
  expectReadError("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 1 2\n", MeshFormat::kObj, ErrorCode::kInvalidMesh,
                  "no faces");
  ReadLimits limits;
  limits.max_vertices = 2;
  expectReadError("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", MeshFormat::kObj, ErrorCode::kTooLarge,
                  "OBJ line 3", limits);
}

}  // namespace
}  // namespace heatgeo::core
