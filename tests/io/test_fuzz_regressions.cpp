// Inputs found by the fuzz targets (fuzz/, scripts/fuzz.sh): each once crashed
// a target or broke an invariant; each is kept here as it was found.
#include <gtest/gtest.h>

#include <string>

#include "heatgeo/io.h"
#include "io_test_support.h"

namespace heatgeo::core {
namespace {

using testing::expectError;

// fuzz_stl, crash-b038a70e: an ascii STL corner at 5.6e47 is a finite double
// but beyond float32, so writing the mesh back as binary STL produced Inf,
// and the file did not read back. writeStl now refuses such a mesh.
TEST(FuzzRegressions, StlWriterRefusesCoordinatesBeyondFloat32) {
  const std::string input = "solid |et\n  facet normal 0 0 0\n    outer loop\n      vertex 0 0 0" +
                            std::string(48, '5') +
                            "\n         vertex 0 0 2\n     vertex 0 1 0\n    endloop\n"
                            "   endfacet\nendsolid\n";
  ReadResult r = readMesh(input, MeshFormat::kStl);
  ASSERT_EQ(r.mesh.numFaces(), 1u);
  EXPECT_DOUBLE_EQ(r.mesh.vertices[0][2], 5.555555555555555555e47);
  expectError([&] { writeMesh(r.mesh, MeshFormat::kStl); }, ErrorCode::kInvalidMesh,
              "beyond its range");
  // The exact formats still carry it.
  for (MeshFormat f :
       {MeshFormat::kOff, MeshFormat::kObj, MeshFormat::kPly, MeshFormat::kJson, MeshFormat::kRaw})
    EXPECT_EQ(readMesh(writeMesh(r.mesh, f), f).mesh.vertices, r.mesh.vertices);
}

}  // namespace
}  // namespace heatgeo::core
