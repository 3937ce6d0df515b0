// Format names, extensions, sniffing, and readMeshFile.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "heatgeo/io.h"
#include "io_test_support.h"

namespace heatgeo::core {
namespace {

using testing::expectError;

TEST(FormatNames, NamesAndExtensionsAreCaseInsensitive) {
  EXPECT_EQ(formatFromName("off"), MeshFormat::kOff);
  EXPECT_EQ(formatFromName("OBJ"), MeshFormat::kObj);
  EXPECT_EQ(formatFromName("Ply"), MeshFormat::kPly);
  EXPECT_EQ(formatFromName("stl"), MeshFormat::kStl);
  EXPECT_EQ(formatFromName("json"), MeshFormat::kJson);
  EXPECT_EQ(formatFromName("raw"), MeshFormat::kRaw);
  EXPECT_EQ(formatFromName("XYZ"), MeshFormat::kXyz);
  EXPECT_EQ(formatFromName("pts"), MeshFormat::kXyz);
  EXPECT_EQ(formatFromName("vrml"), std::nullopt);
  EXPECT_EQ(formatFromName(""), std::nullopt);
  EXPECT_EQ(formatFromExtension("a/b/mesh.OFF"), MeshFormat::kOff);
  EXPECT_EQ(formatFromExtension("mesh.stl"), MeshFormat::kStl);
  EXPECT_EQ(formatFromExtension("mesh"), std::nullopt);
  EXPECT_EQ(formatFromExtension("mesh.txt"), std::nullopt);
  for (MeshFormat f : {MeshFormat::kOff, MeshFormat::kObj, MeshFormat::kPly, MeshFormat::kStl,
                       MeshFormat::kJson, MeshFormat::kRaw, MeshFormat::kXyz})
    EXPECT_EQ(formatFromName(formatName(f)), f);
}

TEST(Sniffing, RecognisesEveryFormat) {
  EXPECT_EQ(sniffFormat("OFF\n3 1 0\n"), MeshFormat::kOff);
  EXPECT_EQ(sniffFormat("# Output of a CGAL tool\n#CBP\n\nOFF\n926 1848 0\n"), MeshFormat::kOff);
  EXPECT_EQ(sniffFormat("COFF\n"), MeshFormat::kOff);
  EXPECT_EQ(sniffFormat("# Blender\nmtllib x.mtl\no Cube\nv 1 1 1\n"), MeshFormat::kObj);
  EXPECT_EQ(sniffFormat("v 0 0 0\n"), MeshFormat::kObj);
  EXPECT_EQ(sniffFormat("ply\nformat ascii 1.0\n"), MeshFormat::kPly);
  EXPECT_EQ(sniffFormat("solid cube\nfacet normal 0 0 1\n"), MeshFormat::kStl);
  EXPECT_EQ(sniffFormat("  \n{\"vertices\": []}"), MeshFormat::kJson);
  EXPECT_EQ(sniffFormat("HGEO\x01"), MeshFormat::kRaw);
  // Binary STL is recognised by its size, whatever its header says.
  std::string stl(80, 'z');
  testing::put(stl, std::uint32_t{1});
  stl.append(50, '\0');
  EXPECT_EQ(sniffFormat(stl), MeshFormat::kStl);
}

TEST(Sniffing, UnknownContentIsUnsupported) {
  for (std::string_view bytes :
       {std::string_view(""), std::string_view("hello world\n"), std::string_view("\x89PNG\r\n")}) {
    expectError([&] { sniffFormat(bytes); }, ErrorCode::kUnsupportedFormat, "no mesh format");
    expectError([&] { readMesh(bytes); }, ErrorCode::kUnsupportedFormat, "no mesh format");
  }
}

TEST(ReadMeshFile, PicksTheFormatByExtensionThenBySniffing) {
  const auto dir = std::filesystem::temp_directory_path() / "heatgeo_test_io_sniff";
  std::filesystem::create_directories(dir);
  const std::string off = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  {
    std::ofstream(dir / "tri.txt", std::ios::binary) << off;
    std::ofstream(dir / "tri.off", std::ios::binary) << off;
    std::ofstream(dir / "tri.obj", std::ios::binary) << off;  // wrong extension
  }
  EXPECT_EQ(readMeshFile(dir / "tri.txt").stats.format, MeshFormat::kOff);
  EXPECT_EQ(readMeshFile(dir / "tri.off").mesh.numFaces(), 1u);
  // The extension wins over the content: an OFF body read as OBJ fails.
  expectError([&] { readMeshFile(dir / "tri.obj"); }, ErrorCode::kInvalidInput, "OBJ line");
  EXPECT_EQ(readMeshFile(dir / "tri.obj", MeshFormat::kOff).mesh.numFaces(), 1u);
  expectError([&] { readMeshFile(dir / "missing.off"); }, ErrorCode::kIo, "missing.off");
  ReadLimits limits;
  limits.max_bytes = 8;
  expectError([&] { readMeshFile(dir / "tri.off", MeshFormat::kAuto, limits); },
              ErrorCode::kTooLarge, "over the limit of 8");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace heatgeo::core
