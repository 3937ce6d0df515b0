// bench_subdivide: large meshes from a real one by repeated 1-to-4 midpoint
// subdivision (heatgeo::core::subdivide), for benchmarks at sizes no demo
// mesh has. Each level quadruples the faces and keeps the shape exactly
// (positions are interpolated, not smoothed), so the geometry, the creases
// and the relative triangle quality of the original are kept.
//
//   bench_subdivide INPUT OUT_DIR [--levels 1,2,3] [--format ply|off]
//
// writes OUT_DIR/<stem>-s<level>.<format> for each level and prints one
// line per file: path, vertices, faces. PLY is binary (little-endian
// doubles), OFF is text.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "heatgeo/generators.h"
#include "heatgeo/io.h"

namespace {

[[noreturn]] void usage(const std::string& message) {
  std::fprintf(stderr,
               "bench_subdivide: %s\nusage: bench_subdivide INPUT OUT_DIR [--levels 1,2,3] "
               "[--format ply|off]\n",
               message.c_str());
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  std::string input, out_dir;
  std::set<int> levels{1, 2, 3};
  heatgeo::core::MeshFormat format = heatgeo::core::MeshFormat::kPly;
  std::string extension = "ply";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--levels" && i + 1 < argc) {
      levels.clear();
      std::stringstream ss(argv[++i]);
      std::string item;
      while (std::getline(ss, item, ',')) {
        const int l = std::atoi(item.c_str());
        if (l < 1 || l > 8) usage("levels must be 1..8");
        levels.insert(l);
      }
    } else if (a == "--format" && i + 1 < argc) {
      extension = argv[++i];
      if (extension == "ply") format = heatgeo::core::MeshFormat::kPly;
      else if (extension == "off") format = heatgeo::core::MeshFormat::kOff;
      else usage("format must be ply or off");
    } else if (!a.empty() && a[0] == '-') {
      usage("unknown option " + a);
    } else if (input.empty()) {
      input = a;
    } else if (out_dir.empty()) {
      out_dir = a;
    } else {
      usage("too many arguments");
    }
  }
  if (input.empty() || out_dir.empty() || levels.empty()) usage("INPUT and OUT_DIR are required");

  try {
    heatgeo::core::Mesh mesh = heatgeo::core::readMeshFile(input).mesh;
    std::filesystem::create_directories(out_dir);
    const std::string stem = std::filesystem::path(input).stem().string();
    for (int level = 1; level <= *levels.rbegin(); ++level) {
      mesh = heatgeo::core::subdivide(mesh);
      if (!levels.count(level)) continue;
      const std::filesystem::path path =
          std::filesystem::path(out_dir) / (stem + "-s" + std::to_string(level) + "." + extension);
      const std::string bytes = heatgeo::core::writeMesh(mesh, format);
      std::ofstream out(path, std::ios::binary);
      out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
      if (!out) throw std::runtime_error("cannot write " + path.string());
      std::printf("%s %zu %zu\n", path.c_str(), mesh.numVertices(), mesh.numFaces());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_subdivide: %s\n", e.what());
    return 1;
  }
  return 0;
}
