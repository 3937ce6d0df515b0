// bench_cloud_resample: a mesh's surface sampled uniformly by area (not its
// vertices) as a cloud, against exact geodesics on the mesh with the
// samples inserted as vertices (each splits the triangle it falls in), by
// heatgeo's own exact method (docs/algorithm.md#exact-geodesics-method-exact).
// It tells a cloud's sampling from its method: the same count of points
// placed uniformly, and more of them.
//
//   bench_cloud_resample MESH_FILE POINTS [--seed S] [--sources N] [--factor auto|simplicial|supernodal]
// One JSON line: the mean relative error over N spread sample sources, the
// prepare statistics that say which path the cloud took.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "heatgeo/exact_geodesics.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/io.h"
#include "heatgeo/process_init.h"

namespace {

using namespace heatgeo::core;

double area(const Vec3& a, const Vec3& b, const Vec3& c) {
  const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  return 0.5 * std::hypot(u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                          u[0] * v[1] - u[1] * v[0]);
}

// `count` points uniform by area, each inserted into `mesh` as a vertex
// splitting the piece of its face it falls in; returns their indices.
std::vector<std::uint32_t> sampleInto(Mesh& mesh, std::size_t count, unsigned seed) {
  std::vector<double> cumulative;
  double total = 0;
  for (const Triangle& f : mesh.faces) {
    total += area(mesh.vertices[f[0]], mesh.vertices[f[1]], mesh.vertices[f[2]]);
    cumulative.push_back(total);
  }
  std::vector<std::vector<Triangle>> pieces(mesh.faces.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) pieces[f] = {mesh.faces[f]};
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(0, 1);
  std::vector<std::uint32_t> samples;
  while (samples.size() < count) {
    const auto f = static_cast<std::size_t>(
        std::lower_bound(cumulative.begin(), cumulative.end(), uniform(rng) * total) -
        cumulative.begin());
    double r1 = uniform(rng), r2 = uniform(rng);
    if (r1 + r2 > 1) r1 = 1 - r1, r2 = 1 - r2;
    const Triangle t = mesh.faces[f];
    Vec3 p;
    for (int i = 0; i < 3; ++i) {
      p[i] = mesh.vertices[t[0]][i] * (1 - r1 - r2) + mesh.vertices[t[1]][i] * r1 +
             mesh.vertices[t[2]][i] * r2;
    }
    // The piece that holds p: its three sub-areas sum to its own.
    auto& own = pieces[f];
    std::size_t best = 0;
    double best_gap = INFINITY;
    for (std::size_t k = 0; k < own.size(); ++k) {
      const Vec3 &a = mesh.vertices[own[k][0]], &b = mesh.vertices[own[k][1]],
                 &c = mesh.vertices[own[k][2]];
      const double gap = area(p, b, c) + area(a, p, c) + area(a, b, p) - area(a, b, c);
      if (gap < best_gap) best_gap = gap, best = k;
    }
    const auto v = static_cast<std::uint32_t>(mesh.vertices.size());
    mesh.vertices.push_back(p);
    const Triangle s = own[best];
    own[best] = {s[0], s[1], v};
    own.push_back({s[1], s[2], v});
    own.push_back({s[2], s[0], v});
    samples.push_back(v);
  }
  mesh.faces.clear();
  for (const auto& own : pieces) mesh.faces.insert(mesh.faces.end(), own.begin(), own.end());
  return samples;
}

}  // namespace

int main(int argc, char** argv) {
  initProcessThreading();
  if (argc < 3) {
    std::fprintf(stderr, "usage: bench_cloud_resample MESH_FILE POINTS [--seed S] [--sources N] "
                         "[--factor auto|simplicial|supernodal]\n");
    return 2;
  }
  const std::string file = argv[1];
  const auto count = static_cast<std::size_t>(std::atol(argv[2]));
  unsigned seed = 7;
  int sources = 5;
  PrepareOptions options;
  for (int a = 3; a + 1 < argc; a += 2) {
    const std::string arg = argv[a], value = argv[a + 1];
    if (arg == "--seed") seed = static_cast<unsigned>(std::atoi(value.c_str()));
    if (arg == "--sources") sources = std::atoi(value.c_str());
    if (arg == "--factor" && value == "simplicial") options.method = FactorMethod::kSimplicial;
    if (arg == "--factor" && value == "supernodal") options.method = FactorMethod::kSupernodal;
  }
  Mesh mesh = readMeshFile(file).mesh;
  const std::vector<std::uint32_t> samples = sampleInto(mesh, count, seed);
  const ExactGeodesics exact(mesh);
  Mesh cloud;
  for (std::uint32_t v : samples) cloud.vertices.push_back(mesh.vertices[v]);
  const auto solver = HeatSolver::prepare(cloud, options);
  double sum = 0;
  for (int k = 0; k < sources; ++k) {
    const auto s = static_cast<std::uint32_t>(static_cast<std::size_t>(k) * count /
                                              static_cast<std::size_t>(sources));
    const std::vector<double> truth = exact.distance(std::vector{Source::atVertex(samples[s])});
    const std::vector<double> heat = solver->distance(std::vector{Source::atVertex(s)});
    double relative = 0;
    std::size_t counted = 0;
    for (std::size_t i = 0; i < count; ++i) {
      const double e = truth[samples[i]];
      if (!(std::isfinite(e) && e > 0) || !std::isfinite(heat[i])) continue;
      relative += std::abs(heat[i] - e) / e;
      ++counted;
    }
    sum += counted ? relative / static_cast<double>(counted) : 0.0;
  }
  const PrepareStats& st = solver->stats();
  std::printf("{\"mesh\": \"%s\", \"points\": %zu, \"seed\": %u, \"mean_relative\": %.6g, "
              "\"supernodal\": %s, \"refined_vertices\": %zu, \"merged_faces\": %zu}\n",
              file.c_str(), count, seed, sum / sources, st.supernodal ? "true" : "false",
              st.inserted_vertices, st.merged_faces);
  return 0;
}
