// bench_cloud_accuracy: the point-cloud heat method on the vertices of real
// meshes, against CGAL's exact geodesics on the mesh the points came from
// (docs/point-clouds.md, bench/cloud_accuracy.sh). For every mesh it writes
// the vertices as they are ("clean") and, once for each of --noise-seeds
// seeds (S, S+1, ...), with Gaussian noise of --noise × the mean
// nearest-neighbour spacing added to every coordinate ("noise-<seed>"), each
// case into OUT/<mesh>-<case>/:
//   points.xyz      the cloud, one point a line
//   sources.txt     the source point indices, one a line (spread in index order)
//   exact_<k>.txt   CGAL's exact distance on the mesh from source k, per point
//   heatgeo_<k>.txt heatgeo's distance on the cloud from source k, per point
// and, for the clean case only, mesh_<k>.txt: heatgeo's default on the mesh
// itself, for reference. A peer (bench/peers/gc_cloud.cpp) reads the same
// points and sources; bench/cloud_accuracy_doc.py compares every file with
// the exact one. One JSON line per case on stdout (sizes and timings).
//
//   bench_cloud_accuracy --out DIR [--sources N] [--noise F] [--seed S]
//                        [--noise-seeds N] [--time-factor F] MESH_FILE...
// One draw of noise moves a small cloud's error by up to a factor of two,
// so the noisy error is read as the mean over several (default 5, S = 1).
// --time-factor sets the clouds' PrepareOptions::time_factor (default 1), for sweeps.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "exact_geodesics.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/io.h"
#include "heatgeo/point_cloud.h"
#include "heatgeo/process_init.h"
#include "bench_timing.h"

namespace {

using heatgeo::cgal_oracle::ExactGeodesics;
using namespace heatgeo::core;
using bench_timing::Clock;
using bench_timing::msSince;
namespace fs = std::filesystem;

void writeValues(const fs::path& path, const std::vector<double>& values) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) {
    std::fprintf(stderr, "cannot write %s\n", path.c_str());
    std::exit(1);
  }
  for (double v : values) std::fprintf(f, "%.17g\n", v);
  std::fclose(f);
}

void writeCloud(const fs::path& dir, const std::vector<Vec3>& points,
                const std::vector<std::uint32_t>& sources) {
  fs::create_directories(dir);
  std::FILE* f = std::fopen((dir / "points.xyz").c_str(), "w");
  for (const Vec3& p : points) std::fprintf(f, "%.17g %.17g %.17g\n", p[0], p[1], p[2]);
  std::fclose(f);
  f = std::fopen((dir / "sources.txt").c_str(), "w");
  for (std::uint32_t s : sources) std::fprintf(f, "%u\n", s);
  std::fclose(f);
}

struct Options {
  fs::path out;
  int sources = 5;
  double noise = 0.1;
  unsigned seed = 1;
  unsigned noise_seeds = 5;
  double time_factor = 1.0;  // the clouds' PrepareOptions::time_factor (a sweep's)
  std::vector<std::string> meshes;
};

// Prepares `solver_input` (a cloud or the mesh), answers every source and
// writes prefix_<k>.txt; returns {prepare_ms, mean query_ms}.
std::pair<double, double> solveAll(const Mesh& solver_input,
                                   const std::vector<std::uint32_t>& sources, const fs::path& dir,
                                   const std::string& prefix, const PrepareOptions& options = {}) {
  const auto start = Clock::now();
  const auto solver = HeatSolver::prepare(solver_input, options);
  const double prepare_ms = msSince(start);
  double query_ms = 0;
  for (std::size_t k = 0; k < sources.size(); ++k) {
    const std::vector<Source> set{Source::atVertex(sources[k])};
    const auto q = Clock::now();
    const std::vector<double> d = solver->distance(set);
    query_ms += msSince(q);
    writeValues(dir / (prefix + "_" + std::to_string(k) + ".txt"), d);
  }
  return {prepare_ms, query_ms / static_cast<double>(sources.size())};
}

void runMesh(const Options& o, const std::string& file) {
  const Mesh mesh = readMeshFile(file).mesh;
  const std::string stem = fs::path(file).stem().string();
  const std::size_t n = mesh.numVertices();
  std::vector<std::uint32_t> sources;
  for (int i = 0; i < o.sources; ++i) {
    sources.push_back(static_cast<std::uint32_t>(static_cast<std::size_t>(i) * n /
                                                 static_cast<std::size_t>(o.sources)));
  }
  ExactGeodesics exact(mesh);
  std::vector<std::vector<double>> truth;
  for (std::uint32_t s : sources) {
    const std::vector<Source> set{Source::atVertex(s)};
    truth.push_back(exact.distances(set));
  }
  const double spacing = pointSpacing(mesh.vertices).mean;
  for (unsigned draw = 0; draw <= o.noise_seeds; ++draw) {
    const bool noisy = draw > 0;
    const unsigned seed = o.seed + draw - 1;
    std::vector<Vec3> points = mesh.vertices;
    if (noisy) {
      std::mt19937 rng(seed);
      std::normal_distribution<double> noise(0.0, o.noise * spacing);
      for (Vec3& p : points) {
        for (double& x : p) x += noise(rng);
      }
    }
    const std::string name = stem + (noisy ? "-noise-" + std::to_string(seed) : "-clean");
    const fs::path dir = o.out / name;
    writeCloud(dir, points, sources);
    for (std::size_t k = 0; k < sources.size(); ++k) {
      writeValues(dir / ("exact_" + std::to_string(k) + ".txt"), truth[k]);
    }
    PrepareOptions cloud_options;
    cloud_options.time_factor = o.time_factor;
    const auto [prepare_ms, query_ms] =
        solveAll(Mesh{points, {}}, sources, dir, "heatgeo", cloud_options);
    if (!noisy) solveAll(mesh, sources, dir, "mesh");
    std::printf(
        "{\"case\": \"%s\", \"mesh\": \"%s\", \"noisy\": %s, \"points\": %zu, "
        "\"spacing\": %.6g, \"noise_sigma\": %.6g, \"sources\": %d, \"prepare_ms\": %.3f, "
        "\"query_ms\": %.3f}\n",
        name.c_str(), fs::path(file).filename().c_str(), noisy ? "true" : "false", n, spacing,
        noisy ? o.noise * spacing : 0.0, o.sources, prepare_ms, query_ms);
    std::fflush(stdout);
  }
}

}  // namespace

int main(int argc, char** argv) {
  initProcessThreading();
  Options o;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    auto next = [&]() -> const char* {
      if (a + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", arg.c_str());
        std::exit(2);
      }
      return argv[++a];
    };
    if (arg == "--out") {
      o.out = next();
    } else if (arg == "--sources") {
      o.sources = std::atoi(next());
    } else if (arg == "--noise") {
      o.noise = std::atof(next());
    } else if (arg == "--seed") {
      o.seed = static_cast<unsigned>(std::atoi(next()));
    } else if (arg == "--noise-seeds") {
      o.noise_seeds = static_cast<unsigned>(std::atoi(next()));
    } else if (arg == "--time-factor") {
      o.time_factor = std::atof(next());
    } else {
      o.meshes.push_back(arg);
    }
  }
  if (o.out.empty() || o.meshes.empty() || o.sources < 1) {
    std::fprintf(stderr,
                 "usage: bench_cloud_accuracy --out DIR [--sources N] [--noise F] [--seed S] "
                 "[--noise-seeds N] [--time-factor F] MESH_FILE...\n");
    return 2;
  }
  for (const std::string& m : o.meshes) runMesh(o, m);
  return 0;
}
