// bench_exact: heatgeo's exact geodesics against CGAL's exact method
// (Surface_mesh_shortest_path) in one process, on the same meshes and the
// same sources: query time (medians over --runs, the two alternating),
// memory, and the largest relative difference between the two at any vertex.
//
//   bench_exact [--runs 3] [--sources 1] [--no-cgal] MESH...
//
// prints one JSON line per mesh. Memory: heatgeo's prepared arrays
// (bytesHeld) plus the query's peak queue (ExactStats::peak_bytes); CGAL's is
// the heap growth (mallinfo2) from before its mesh is built to after its
// query, with the sequence tree still held.
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include "exact_geodesics.h"
#include "heatgeo/exact_geodesics.h"
#include "heatgeo/io.h"
#include "heatgeo/process_init.h"
#include "bench_timing.h"

namespace {

using bench_timing::median;

using heatgeo::core::Source;

std::size_t heapBytes() {
  const struct mallinfo2 mi = mallinfo2();
  return mi.uordblks + mi.hblkhd;
}

template <class F>
double timeMs(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

double worstRelative(const std::vector<double>& a, const std::vector<double>& e) {
  double worst = 0;
  for (std::size_t i = 0; i < e.size(); ++i) {
    if (std::isinf(e[i]) && std::isinf(a[i])) continue;
    if (!(e[i] > 0)) continue;
    worst = std::max(worst, std::abs(a[i] - e[i]) / e[i]);
  }
  return worst;
}

void benchMesh(const std::string& path, int runs, std::size_t count, bool with_cgal) {
  const heatgeo::core::Mesh mesh = heatgeo::core::readMeshFile(path).mesh;
  std::vector<Source> sources;
  for (std::size_t i = 0; i < count; ++i) {
    sources.push_back(Source::atVertex(static_cast<std::uint32_t>(i * mesh.numVertices() / count)));
  }
  std::vector<double> ours, cgal, ours_ms, cgal_ms;
  heatgeo::core::ExactStats stats;
  std::unique_ptr<heatgeo::core::ExactGeodesics> exact;
  const double prepare_ms = timeMs([&] { exact = std::make_unique<heatgeo::core::ExactGeodesics>(mesh); });
  const std::size_t held = exact->bytesHeld();
  std::size_t cgal_bytes = 0;
  double cgal_build_ms = 0;
  // The two alternate run by run, so that a busy spell of a shared machine
  // falls on both rather than on one.
  for (int r = 0; r < runs; ++r) {
    ours_ms.push_back(timeMs([&] { ours = exact->distance(sources, {}, &stats); }));
    if (!with_cgal) continue;
    const std::size_t before = heapBytes();
    std::unique_ptr<heatgeo::cgal_oracle::ExactGeodesics> oracle;
    cgal_build_ms =
        timeMs([&] { oracle = std::make_unique<heatgeo::cgal_oracle::ExactGeodesics>(mesh); });
    cgal_ms.push_back(timeMs([&] { cgal = oracle->distances(sources); }));
    cgal_bytes = std::max(cgal_bytes, heapBytes() - before);
  }
  if (!with_cgal) cgal_ms.push_back(0);
  if (!with_cgal) cgal = ours;
  const double ours_med = median(ours_ms), cgal_med = median(cgal_ms);
  std::printf(
      "{\"mesh\": \"%s\", \"vertices\": %zu, \"faces\": %zu, \"sources\": %zu, \"runs\": %d, "
      "\"heatgeo_exact_ms\": %.3f, \"heatgeo_prepare_ms\": %.3f, \"cgal_exact_ms\": %.3f, "
      "\"cgal_mesh_ms\": %.3f, \"speedup\": %.2f, \"max_relative_difference\": %.3g, "
      "\"heatgeo_bytes_held\": %zu, \"heatgeo_query_peak_bytes\": %zu, \"cgal_bytes\": %zu, "
      "\"windows_propagated\": %zu, \"windows_pruned\": %zu, \"pseudo_sources\": %zu}\n",
      path.c_str(), mesh.numVertices(), mesh.numFaces(), count, runs, ours_med, prepare_ms,
      cgal_med, cgal_build_ms, cgal_med / ours_med, worstRelative(ours, cgal), held,
      stats.peak_bytes, cgal_bytes, stats.windows_propagated, stats.windows_pruned,
      stats.pseudo_sources);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  heatgeo::core::initProcessThreading();
  int runs = 3;
  std::size_t count = 1;
  bool with_cgal = true;
  std::vector<std::string> meshes;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--runs" && i + 1 < argc) {
      runs = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--no-cgal") {
      with_cgal = false;
    } else if (a == "--sources" && i + 1 < argc) {
      count = static_cast<std::size_t>(std::max(1, std::atoi(argv[++i])));
    } else {
      meshes.push_back(a);
    }
  }
  if (meshes.empty()) {
    std::fprintf(stderr, "usage: bench_exact [--runs 3] [--sources 1] [--no-cgal] MESH...\n");
    return 2;
  }
  try {
    for (const std::string& m : meshes) benchMesh(m, runs, count, with_cgal);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_exact: %s\n", e.what());
    return 1;
  }
  return 0;
}
