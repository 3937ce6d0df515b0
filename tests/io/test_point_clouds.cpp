// Point clouds through the readers: PLY without faces (ascii and binary),
// xyz / pts text, JSON {"points": ...} and raw with nf = 0, accepted only
// where ReadLimits::point_clouds allows and as strictly bounded as meshes.
#include <gtest/gtest.h>

#include <string>

#include "heatgeo/io.h"
#include "io_test_support.h"

namespace heatgeo::core {
namespace {

using testing::expectReadError;
using testing::put;

ReadLimits clouds() {
  ReadLimits limits;
  limits.point_clouds = true;
  return limits;
}

const Mesh kTriple{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0.5}}, {}};

TEST(PointClouds, XyzWithCommentsExtraColumnsAndCount) {
  const std::string text = "# scan\n3\n0 0 0 0 0 1\n1 0 0  0.1 0.2 0.9 255\n\n0 1 0.5 # last\n";
  const ReadResult r = readMesh(text, MeshFormat::kAuto, clouds());
  EXPECT_EQ(r.stats.format, MeshFormat::kXyz);
  EXPECT_EQ(r.mesh.vertices, kTriple.vertices);
  EXPECT_TRUE(r.mesh.faces.empty());
  EXPECT_EQ(
      readMesh(writeMesh(kTriple, MeshFormat::kXyz), MeshFormat::kXyz, clouds()).mesh.vertices,
      kTriple.vertices);
}

TEST(PointClouds, XyzErrorsAreClear) {
  expectReadError("0 0 0\n1 0 0\n0 1 nan\n", MeshFormat::kXyz, ErrorCode::kInvalidMesh,
                  "non-finite", clouds());
  expectReadError("0 0 0\n1 0\n", MeshFormat::kXyz, ErrorCode::kInvalidInput, "line 2", clouds());
  expectReadError("0 0 0\n1 0 x\n", MeshFormat::kXyz, ErrorCode::kInvalidInput, "'x'", clouds());
  expectReadError("0 0 0\n1 0 0 red\n", MeshFormat::kXyz, ErrorCode::kInvalidInput, "'red'",
                  clouds());
  expectReadError("0 0 0\n1 0 0\n", MeshFormat::kXyz, ErrorCode::kInvalidMesh, "at least 3",
                  clouds());
  expectReadError("", MeshFormat::kXyz, ErrorCode::kInvalidMesh, "0 points", clouds());
  expectReadError("99999999999\n0 0 0\n", MeshFormat::kXyz, ErrorCode::kTooLarge, "limit",
                  clouds());
  expectReadError("1000\n0 0 0\n1 0 0\n", MeshFormat::kXyz, ErrorCode::kInvalidInput, "truncated",
                  clouds());
  expectReadError("4\n0 0 0\n1 0 0\n0 1 0\n", MeshFormat::kXyz, ErrorCode::kInvalidInput,
                  "declares 4 points", clouds());
  ReadLimits few = clouds();
  few.max_vertices = 2;
  expectReadError("0 0 0\n1 0 0\n0 1 0\n", MeshFormat::kXyz, ErrorCode::kTooLarge, "limit", few);
}

TEST(PointClouds, RefusedWhereOnlyMeshesAreAllowed) {
  expectReadError("0 0 0\n1 0 0\n0 1 0\n", MeshFormat::kAuto, ErrorCode::kInvalidMesh, "no faces");
  expectReadError(writeMesh(kTriple, MeshFormat::kPly), MeshFormat::kPly, ErrorCode::kInvalidMesh,
                  "no faces");
  expectReadError("{\"points\": [[0,0,0],[1,0,0],[0,1,0]]}", MeshFormat::kJson,
                  ErrorCode::kInvalidMesh, "no faces");
  // An OFF whose faces were all dropped stays an error even where clouds are allowed.
  expectReadError("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 0 1\n", MeshFormat::kOff,
                  ErrorCode::kInvalidMesh, "no faces", clouds());
}

TEST(PointClouds, PlyWithoutFacesAsciiAndBinary) {
  const std::string ascii =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nproperty float nx\nproperty float ny\nproperty float nz\nend_header\n"
      "0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0.5 0 0 1\n";
  const ReadResult a = readMesh(ascii, MeshFormat::kAuto, clouds());
  EXPECT_EQ(a.mesh.vertices, kTriple.vertices);
  EXPECT_TRUE(a.mesh.faces.empty());
  // The writer's binary form with "element face 0".
  const ReadResult b = readMesh(writeMesh(kTriple, MeshFormat::kPly), MeshFormat::kPly, clouds());
  EXPECT_EQ(b.mesh.vertices, kTriple.vertices);
  EXPECT_TRUE(b.mesh.faces.empty());
  expectReadError(
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n0 0 0\n1 0 0\n0 1 inf\n",
      MeshFormat::kPly, ErrorCode::kInvalidMesh, "non-finite", clouds());
}

TEST(PointClouds, JsonPoints) {
  const ReadResult r =
      readMesh("{\"points\": [[0, 0, 0], [1, 0, 0], [0, 1, 0.5]], \"name\": \"scan\"}",
               MeshFormat::kAuto, clouds());
  EXPECT_EQ(r.mesh.vertices, kTriple.vertices);
  EXPECT_TRUE(r.mesh.faces.empty());
  expectReadError("{\"points\": [[0,0,0],[1,0,0],[0,1,0]], \"faces\": [[0,1,2]]}",
                  MeshFormat::kJson, ErrorCode::kInvalidInput, "takes no faces", clouds());
  expectReadError("{\"points\": [[0,0,0]], \"vertices\": [[1,0,0]]}", MeshFormat::kJson,
                  ErrorCode::kInvalidInput, "\"points\"", clouds());
  expectReadError("{\"points\": [[0,0,0],[1,0],[0,1,0]]}", MeshFormat::kJson,
                  ErrorCode::kInvalidInput, "expected 3", clouds());
}

TEST(PointClouds, RawWithNoFaces) {
  const std::string raw = writeMesh(kTriple, MeshFormat::kRaw);
  const ReadResult r = readMesh(raw, MeshFormat::kAuto, clouds());
  EXPECT_EQ(r.mesh.vertices, kTriple.vertices);
  EXPECT_TRUE(r.mesh.faces.empty());
  std::string huge = raw.substr(0, 24);
  huge.replace(16, 4, std::string("\xff\xff\xff\x0f", 4));  // nv = 268M
  expectReadError(huge, MeshFormat::kRaw, ErrorCode::kTooLarge, "limit", clouds());
}

}  // namespace
}  // namespace heatgeo::core
