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
// itself, for reference, and cut_<k>.txt: the cloud without its shortcuts
// (findShortcuts), which tells how much of its error they are. A peer (bench/peers/gc_cloud.cpp) reads the same
// points and sources; bench/cloud_accuracy_doc.py compares every file with
// the exact one. One JSON line per case on stdout (sizes, timings, and the
// clean case's shortcut count).
//
//   bench_cloud_accuracy --out DIR [--sources N] [--noise F] [--seed S]
//                        [--noise-seeds N] [--time-factor F] MESH_FILE...
// One draw of noise moves a small cloud's error by up to a factor of two,
// so the noisy error is read as the mean over several (default 5, S = 1).
// --time-factor sets the clouds' PrepareOptions::time_factor (default 1), for sweeps.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <queue>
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

// The cloud's shortcuts: edges of its local triangulations whose ends are
// more than kShortcutRatio times farther apart along the mesh's edges than
// in space (two parts of the surface closer than the cloud can tell apart).
// Edge paths overestimate geodesics by a few tens of percent at most, so
// the ratio is one no true neighbour comes near.
constexpr double kShortcutRatio = 5.0;
struct Shortcuts {
  std::size_t edges = 0;
  // The cloud's triangulation without the faces on a shortcut edge: what
  // the cloud would give were its parts told apart.
  std::shared_ptr<CloudTriangulation> cut;
};
Shortcuts findShortcuts(const Mesh& mesh) {
  const std::size_t n = mesh.numVertices();
  std::vector<std::vector<std::pair<std::uint32_t, double>>> adjacent(n);
  auto length = [&](std::uint32_t a, std::uint32_t b) {
    const Vec3 &p = mesh.vertices[a], &q = mesh.vertices[b];
    return std::hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]);
  };
  for (const Triangle& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = f[k], b = f[(k + 1) % 3];
      adjacent[a].emplace_back(b, length(a, b));
      adjacent[b].emplace_back(a, length(a, b));
    }
  }
  std::vector<std::vector<std::uint32_t>> soup_neighbors(n);
  const auto cloud = triangulateCloud(Mesh{mesh.vertices, {}}, 2);
  for (const Triangle& f : cloud->soup.faces) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = std::min(f[k], f[(k + 1) % 3]), b = std::max(f[k], f[(k + 1) % 3]);
      soup_neighbors[a].push_back(b);
    }
  }
  // Dijkstra from each point over the mesh's edges, to the bound its
  // soup edges set; a soup neighbour not reached within it is a shortcut.
  std::vector<double> dist(n, INFINITY);
  std::vector<std::uint32_t> touched;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> shortcut_edges;
  for (std::uint32_t a = 0; a < n; ++a) {
    auto& nb = soup_neighbors[a];
    std::sort(nb.begin(), nb.end());
    nb.erase(std::unique(nb.begin(), nb.end()), nb.end());
    if (nb.empty()) continue;
    double bound = 0;
    for (std::uint32_t b : nb) bound = std::max(bound, kShortcutRatio * length(a, b));
    using Item = std::pair<double, std::uint32_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
    dist[a] = 0;
    touched.push_back(a);
    queue.push({0.0, a});
    while (!queue.empty()) {
      const auto [d, v] = queue.top();
      queue.pop();
      if (d > dist[v] || d > bound) continue;
      for (const auto& [w, l] : adjacent[v]) {
        if (d + l < dist[w]) {
          if (std::isinf(dist[w])) touched.push_back(w);
          dist[w] = d + l;
          queue.push({dist[w], w});
        }
      }
    }
    for (std::uint32_t b : nb) {
      if (dist[b] > kShortcutRatio * length(a, b)) shortcut_edges.emplace_back(a, b);
    }
    for (std::uint32_t v : touched) dist[v] = INFINITY;
    touched.clear();
  }
  // shortcut_edges is sorted: by a, then by b within each sorted list.
  Shortcuts out{shortcut_edges.size(), std::make_shared<CloudTriangulation>(*cloud)};
  auto& faces = out.cut->soup.faces;
  faces.erase(std::remove_if(faces.begin(), faces.end(),
                             [&](const Triangle& f) {
                               for (int k = 0; k < 3; ++k) {
                                 const std::pair<std::uint32_t, std::uint32_t> e =
                                     std::minmax(f[k], f[(k + 1) % 3]);
                                 if (std::binary_search(shortcut_edges.begin(),
                                                        shortcut_edges.end(), e)) {
                                   return true;
                                 }
                               }
                               return false;
                             }),
              faces.end());
  return out;
}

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
    std::size_t shortcuts = 0;
    if (!noisy) {
      solveAll(mesh, sources, dir, "mesh");
      const Shortcuts found = findShortcuts(mesh);
      shortcuts = found.edges;
      PrepareOptions cut_options = cloud_options;
      cut_options.cloud = found.cut;
      solveAll(Mesh{points, {}}, sources, dir, "cut", cut_options);
    }
    std::printf(
        "{\"case\": \"%s\", \"mesh\": \"%s\", \"noisy\": %s, \"points\": %zu, "
        "\"spacing\": %.6g, \"noise_sigma\": %.6g, \"sources\": %d, \"prepare_ms\": %.3f, "
        "\"query_ms\": %.3f, \"shortcuts\": %zu}\n",
        name.c_str(), fs::path(file).filename().c_str(), noisy ? "true" : "false", n, spacing,
        noisy ? o.noise * spacing : 0.0, o.sources, prepare_ms, query_ms, shortcuts);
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
