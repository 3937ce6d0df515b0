// Round trips through writeMesh in every format, and the real meshes from
// libcgal-demo checked against counts read independently of the OFF reader.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "heatgeo/generators.h"
#include "heatgeo/io.h"
#include "io_test_support.h"

namespace heatgeo::core {
namespace {

constexpr MeshFormat kAllFormats[] = {MeshFormat::kOff, MeshFormat::kObj,  MeshFormat::kPly,
                                      MeshFormat::kStl, MeshFormat::kJson, MeshFormat::kRaw};

std::vector<std::pair<std::string, Mesh>> sampleMeshes() {
  return {{"icosphere2", icosphere(2)},
          {"torus", torus(24, 12, 3.0, 0.7)},
          {"irregular", irregularSquare(9, 2.5, 0.3, 7)},
          {"two_components", concatenate(icosphere(1, 0.1), disk(3, 1e3))}};
}

TEST(RoundTrip, ExactFormatsReadBackBitIdentical) {
  // OFF, OBJ and JSON print the shortest decimal that round-trips a double;
  // PLY and the raw buffer store float64: all must give the same bits back.
  for (const auto& [name, mesh] : sampleMeshes()) {
    for (MeshFormat f : kAllFormats) {
      if (f == MeshFormat::kStl) continue;
      SCOPED_TRACE(name + " as " + std::string(formatName(f)));
      const std::string bytes = writeMesh(mesh, f);
      EXPECT_EQ(sniffFormat(bytes), f);
      ReadResult r = readMesh(bytes);
      EXPECT_EQ(r.stats.format, f);
      testing::expectSameMesh(r.mesh, mesh);
      EXPECT_EQ(r.stats.dropped_faces, 0u);
      EXPECT_NO_THROW(validateMesh(r.mesh));
    }
  }
}

TEST(RoundTrip, StlReadsBackWithinFloatPrecision) {
  // STL stores float32 corners, so positions come back rounded to float
  // (relative error <= 2^-24) and vertices are renumbered by first appearance;
  // every face keeps its place and its corners.
  for (const auto& [name, mesh] : sampleMeshes()) {
    SCOPED_TRACE(name);
    ReadResult r = readMesh(writeMesh(mesh, MeshFormat::kStl));
    ASSERT_EQ(r.mesh.numFaces(), mesh.numFaces());
    // Every generated vertex is used by a face and distinct in float32.
    EXPECT_EQ(r.mesh.numVertices(), mesh.numVertices());
    EXPECT_EQ(r.stats.welded_vertices, 3 * mesh.numFaces() - mesh.numVertices());
    for (std::size_t f = 0; f < mesh.numFaces(); ++f) {
      for (int k = 0; k < 3; ++k) {
        const Vec3& got = r.mesh.vertices[r.mesh.faces[f][k]];
        const Vec3& want = mesh.vertices[mesh.faces[f][k]];
        for (int c = 0; c < 3; ++c)
          ASSERT_LE(std::abs(got[c] - want[c]), std::abs(want[c]) * 0x1p-24 + 1e-300)
              << "face " << f << " corner " << k;
      }
    }
    EXPECT_NO_THROW(validateMesh(r.mesh));
  }
}

// ---- The real meshes -------------------------------------------------------

// What an OFF file declares, read with iostreams apart from the reader under
// test: the header counts, and the face lines' vertex counts.
struct OffFacts {
  std::size_t vertices = 0, faces = 0;
  std::size_t triangles_after_split = 0, polygons = 0;
};

OffFacts offFacts(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(in, line)) {
    if (auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    if (line.find_first_not_of(" \t\r") != std::string::npos) lines.push_back(line);
  }
  OffFacts facts;
  EXPECT_GE(lines.size(), 2u);
  EXPECT_EQ(lines[0].substr(0, 3), "OFF");
  std::istringstream(lines[1]) >> facts.vertices >> facts.faces;
  EXPECT_EQ(lines.size(), 2 + facts.vertices + facts.faces) << path;
  for (std::size_t i = 2 + facts.vertices; i < lines.size(); ++i) {
    std::size_t n = 0;
    std::istringstream(lines[i]) >> n;
    facts.triangles_after_split += n - 2;
    facts.polygons += n > 3;
  }
  return facts;
}

TEST(RealMeshes, ReadWithTheCountsTheirFilesDeclare) {
  const std::string dir = HEATGEO_MESH_DIR;
  for (const char* name : {"elephant", "cow", "fandisk", "blobby_3cc", "elephant-with-holes",
                           "cube_quad", "sphere966"}) {
    SCOPED_TRACE(name);
    const std::string path = dir + "/" + name + ".off";
    const OffFacts facts = offFacts(path);
    ReadResult r = readMeshFile(path);
    EXPECT_EQ(r.stats.format, MeshFormat::kOff);
    EXPECT_EQ(r.mesh.numVertices(), facts.vertices);
    EXPECT_EQ(r.mesh.numFaces(), facts.triangles_after_split);
    EXPECT_EQ(r.stats.polygons_triangulated, facts.polygons);
    EXPECT_EQ(r.stats.dropped_faces, 0u);
    EXPECT_NO_THROW(validateMesh(r.mesh));
    // And they survive every format.
    for (MeshFormat f : kAllFormats) {
      ReadResult back = readMesh(writeMesh(r.mesh, f), f);
      EXPECT_EQ(back.mesh.numFaces(), r.mesh.numFaces()) << formatName(f);
    }
  }
}

TEST(RealMeshes, KnownHeaders) {
  // Counts from the files' header lines (head -2), pinned so a silent change
  // of the data set is noticed.
  const std::string dir = HEATGEO_MESH_DIR;
  ReadResult elephant = readMeshFile(dir + "/elephant.off");
  EXPECT_EQ(elephant.mesh.numVertices(), 2775u);
  EXPECT_EQ(elephant.mesh.numFaces(), 5558u);
  ReadResult cube = readMeshFile(dir + "/cube_quad.off");
  EXPECT_EQ(cube.mesh.numVertices(), 8u);
  EXPECT_EQ(cube.mesh.numFaces(), 12u);  // 6 quads, each split in two
  EXPECT_EQ(cube.stats.polygons_triangulated, 6u);
  ReadResult sphere = readMeshFile(dir + "/sphere966.off");  // comments before the header
  EXPECT_EQ(sphere.mesh.numVertices(), 926u);
  EXPECT_EQ(sphere.mesh.numFaces(), 1848u);
}

}  // namespace
}  // namespace heatgeo::core
