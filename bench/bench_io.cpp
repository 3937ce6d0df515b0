// Read-speed benchmark of the mesh readers. Generates a torus of 1.6M vertices
// and 3.2M triangles, writes it in every format to a temporary directory, and
// times readMeshFile (median of several runs, file in the page cache) and
// readMesh on bytes already in memory (the parse alone). Where CGAL reads the
// format, CGAL::IO::read_<FORMAT> into a polygon soup is timed as the peer and
// the ratio reported. One JSON object per line on stdout.
//
//   bench_io [RUNS=5] [MAJOR=1600 MINOR=1000]
#include <CGAL/IO/OBJ.h>
#include <CGAL/IO/OFF.h>
#include <CGAL/IO/PLY.h>
#include <CGAL/IO/STL.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "heatgeo/generators.h"
#include "heatgeo/io.h"
#include "bench_timing.h"

namespace {

using namespace heatgeo::core;
using bench_timing::Clock;
using bench_timing::median;
using Point = CGAL::Simple_cartesian<double>::Point_3;

std::vector<double> timeRuns(int runs, const std::function<void()>& body) {
  std::vector<double> t;
  for (int i = 0; i < runs; ++i) {
    const auto start = Clock::now();
    body();
    t.push_back(std::chrono::duration<double>(Clock::now() - start).count());
  }
  return t;
}

bool cgalRead(MeshFormat f, const std::string& path, std::size_t& faces) {
  std::vector<Point> points;
  std::vector<std::vector<std::size_t>> polygons;
  bool ok = false;
  switch (f) {
    case MeshFormat::kOff:
      ok = CGAL::IO::read_OFF(path, points, polygons);
      break;
    case MeshFormat::kObj:
      ok = CGAL::IO::read_OBJ(path, points, polygons);
      break;
    case MeshFormat::kPly:
      ok = CGAL::IO::read_PLY(path, points, polygons);
      break;
    case MeshFormat::kStl:
      ok = CGAL::IO::read_STL(path, points, polygons);
      break;
    default:
      return false;
  }
  faces = polygons.size();
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
  const int major = argc > 2 ? std::atoi(argv[2]) : 1600;
  const int minor = argc > 3 ? std::atoi(argv[3]) : 1000;
  const Mesh mesh = torus(major, minor, 1.0, 0.3);
  const auto dir = std::filesystem::temp_directory_path() / "heatgeo_bench_io";
  std::filesystem::create_directories(dir);

  for (MeshFormat f : {MeshFormat::kPly, MeshFormat::kRaw, MeshFormat::kStl, MeshFormat::kObj,
                       MeshFormat::kOff, MeshFormat::kJson}) {
    const std::string name(formatName(f));
    const std::string path = (dir / ("torus." + name)).string();
    std::size_t bytes_size = 0;
    {
      const std::string bytes = writeMesh(mesh, f);
      bytes_size = bytes.size();
      std::ofstream(path, std::ios::binary)
          .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    }
    std::size_t faces = 0;
    const double file_s =
        median(timeRuns(runs, [&] { faces = readMeshFile(path).mesh.numFaces(); }));
    if (faces != mesh.numFaces()) {
      std::fprintf(stderr, "%s: read %zu faces, wrote %zu\n", name.c_str(), faces, mesh.numFaces());
      return 1;
    }
    double parse_s = 0;
    {
      std::string bytes(bytes_size, '\0');
      std::ifstream(path, std::ios::binary)
          .read(bytes.data(), static_cast<std::streamsize>(bytes_size));
      parse_s = median(timeRuns(runs, [&] { readMesh(bytes, f); }));
    }
    std::printf(
        "{\"bench\":\"io_read\",\"format\":\"%s\",\"vertices\":%zu,\"faces\":%zu,"
        "\"bytes\":%zu,\"runs\":%d,\"read_file_median_s\":%.4f,\"parse_median_s\":%.4f,"
        "\"mb_per_s\":%.1f",
        name.c_str(), mesh.numVertices(), mesh.numFaces(), bytes_size, runs, file_s, parse_s,
        bytes_size / 1e6 / file_s);
    std::size_t peer_faces = 0;
    const int peer_runs = std::max(1, runs / 2);
    std::vector<double> peer;
    bool peer_ok = true;
    if (f != MeshFormat::kRaw && f != MeshFormat::kJson)
      peer = timeRuns(peer_runs, [&] { peer_ok = cgalRead(f, path, peer_faces) && peer_ok; });
    if (!peer.empty() && peer_ok) {
      const double p = median(peer);
      std::printf(
          ",\"peer\":\"CGAL::IO::read_%s\",\"peer_runs\":%d,\"peer_median_s\":%.4f,"
          "\"peer_faces\":%zu,\"speedup_vs_peer\":%.2f",
          name == "off"   ? "OFF"
          : name == "obj" ? "OBJ"
          : name == "ply" ? "PLY"
                          : "STL",
          peer_runs, p, peer_faces, p / file_s);
    }
    std::printf("}\n");
    std::fflush(stdout);
    std::filesystem::remove(path);
  }
  std::filesystem::remove_all(dir);
  return 0;
}
