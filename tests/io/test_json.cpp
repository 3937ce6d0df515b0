// The JSON reader: both shapes, skipped keys, and every error class.
#include <gtest/gtest.h>

#include "heatgeo/io.h"
#include "io_test_support.h"

namespace heatgeo::core {
namespace {

using testing::expectReadError;
using testing::expectSameMesh;
using testing::tetrahedron;

TEST(JsonReader, ReadsNestedAndFlatShapes) {
  expectSameMesh(readMesh(R"({"vertices": [[0,0,0],[1,0,0],[0,1,0],[0,0,1]],
                   "faces": [[0,2,1],[0,1,3],[0,3,2],[1,2,3]]})",
                          MeshFormat::kJson)
                     .mesh,
                 tetrahedron());
  expectSameMesh(readMesh(R"({"positions": [0,0,0, 1,0,0, 0,1,0, 0,0,1.0],
                              "indices": [0,2,1, 0,1,3, 0,3,2, 1,2,3]})",
                          MeshFormat::kJson)
                     .mesh,
                 tetrahedron());
}

TEST(JsonReader, KeyOrderAndUnknownKeysDoNotMatter) {
  ReadResult r = readMesh(
      R"({"name": "tri", "meta": {"faces": [[9,9,9]], "x": [1, [2, {"y": null}]]},
          "faces": [[0, 1, 2]], "flag": true, "vertices": [[0,0,0],[1.5,0,0],[0,-2e0,0]]})",
      MeshFormat::kJson);
  ASSERT_EQ(r.mesh.numFaces(), 1u);
  EXPECT_EQ(r.mesh.faces[0], (Triangle{0, 1, 2}));
  EXPECT_EQ(r.mesh.vertices[1], (Vec3{1.5, 0, 0}));
  EXPECT_EQ(r.mesh.vertices[2], (Vec3{0, -2, 0}));
  EXPECT_EQ(r.stats.format, MeshFormat::kJson);
}

TEST(JsonReader, AcceptsAByteOrderMark) {
  const std::string_view bytes =
      "\xEF\xBB\xBF{\"positions\": [0,0,0, 1,0,0, 0,1,0], \"indices\": [0,1,2]}";
  EXPECT_EQ(sniffFormat(bytes), MeshFormat::kJson);
  EXPECT_EQ(readMesh(bytes).mesh.numFaces(), 1u);
}

TEST(JsonReader, PolygonsAreSplitAndShortFacesDropped) {
  ReadResult r = readMesh(
      R"({"vertices": [[0,0,0],[1,0,0],[1,1,0],[0,1,0]], "faces": [[0,1,2,3],[0,1],[2,2,3]]})",
      MeshFormat::kJson);
  ASSERT_EQ(r.mesh.numFaces(), 2u);
  EXPECT_EQ(r.mesh.faces[1], (Triangle{0, 2, 3}));
  EXPECT_EQ(r.stats.polygons_triangulated, 1u);
  EXPECT_EQ(r.stats.dropped_faces, 2u);
}

TEST(JsonReader, RejectsBadIndicesAndValues) {
  const std::string_view verts = R"("vertices": [[0,0,0],[1,0,0],[0,1,0]])";
  auto with = [&](std::string_view faces) {
    std::string json = "{";
    json.append(verts).append(", ").append(faces).append("}");
    return json;
  };
  expectReadError(with(R"("faces": [[0,1,3]])"), MeshFormat::kJson, ErrorCode::kInvalidMesh,
                  "JSON: face 0 refers to vertex 3 but the mesh has 3 vertices");
  expectReadError(with(R"("faces": [[0,1,2],[0,-1,2]])"), MeshFormat::kJson,
                  ErrorCode::kInvalidMesh, "face 1 refers to vertex -1");
  expectReadError(with(R"("faces": [[0,1,18446744073709551615]])"), MeshFormat::kJson,
                  ErrorCode::kInvalidMesh, "faces[0][2]");
  expectReadError(with(R"("faces": [[0,1,2.5]])"), MeshFormat::kJson, ErrorCode::kInvalidInput,
                  "faces[0][2] is not an integer");
  expectReadError(with(R"("faces": [[0,1,"2"]])"), MeshFormat::kJson, ErrorCode::kInvalidInput,
                  "faces[0][2] is a string");
  expectReadError(R"({"vertices": [[0,0,1e999],[1,0,0],[0,1,0]], "faces": [[0,1,2]]})",
                  MeshFormat::kJson, ErrorCode::kInvalidMesh, "non-finite");
  expectReadError(R"({"vertices": [[0,0],[1,0,0],[0,1,0]], "faces": [[0,1,2]]})", MeshFormat::kJson,
                  ErrorCode::kInvalidInput, "vertices[0] has 2 coordinates");
  expectReadError(R"({"vertices": [0,0,0], "faces": [[0,1,2]]})", MeshFormat::kJson,
                  ErrorCode::kInvalidInput, "expected an array");
  expectReadError(R"({"positions": [0,0,0,1,0], "indices": [0,1,2]})", MeshFormat::kJson,
                  ErrorCode::kInvalidInput, "positions has 5 numbers");
  expectReadError(R"({"positions": [0,0,0,1,0,0,0,1,0], "indices": [0,1]})", MeshFormat::kJson,
                  ErrorCode::kInvalidInput, "indices has 2 numbers");
}

TEST(JsonReader, RejectsWrongShapes) {
  expectReadError(R"([[0,0,0]])", MeshFormat::kJson, ErrorCode::kInvalidInput,
                  "the top level must be an object");
  expectReadError(R"({"vertices": [[0,0,0]], "indices": [0,1,2]})", MeshFormat::kJson,
                  ErrorCode::kInvalidInput, "mixes");
  expectReadError(R"({"vertices": [[0,0,0]]})", MeshFormat::kJson, ErrorCode::kInvalidInput,
                  "needs both");
  expectReadError(R"({"mesh": 1})", MeshFormat::kJson, ErrorCode::kInvalidInput, "no \"vertices\"");
  expectReadError(R"({"vertices": [], "vertices": [], "faces": []})", MeshFormat::kJson,
                  ErrorCode::kInvalidInput, "appears twice");
  expectReadError(R"({"vertices": [[0,0,0],[1,0,0],[0,1,0]], "faces": []})", MeshFormat::kJson,
                  ErrorCode::kInvalidMesh, "no faces");
}

TEST(JsonReader, RejectsSyntaxErrorsWithTheirByteOffset) {
  expectReadError(R"({"vertices": [[0,0,0],[1,0,0],[0,1,0]], "faces": [[0,1,2]])",
                  MeshFormat::kJson, ErrorCode::kInvalidInput, "JSON byte offset 58");
  expectReadError(R"({"vertices": [[0,0,0],[1,0,0],[0,1,0]], "faces": [[0,1,2]]} x)",
                  MeshFormat::kJson, ErrorCode::kInvalidInput, "JSON byte offset");
  expectReadError("", MeshFormat::kJson, ErrorCode::kInvalidInput, "JSON byte offset");
}

TEST(JsonReader, EnforcesLimits) {
  ReadLimits limits;
  limits.max_vertices = 2;
  expectReadError(R"({"vertices": [[0,0,0],[1,0,0],[0,1,0]], "faces": [[0,1,2]]})",
                  MeshFormat::kJson, ErrorCode::kTooLarge, "more than 2 vertices", limits);
  limits = {};
  limits.max_faces = 1;
  expectReadError(R"({"vertices": [[0,0,0],[1,0,0],[0,1,0],[1,1,0]], "faces": [[0,1,2,3]]})",
                  MeshFormat::kJson, ErrorCode::kTooLarge, "more than 1 faces", limits);
}

}  // namespace
}  // namespace heatgeo::core
