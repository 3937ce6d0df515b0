// Path timing: for each mesh, geodesic paths from one source to 1, 10 and
// 100 targets (heatgeo/geodesic_path.h), split into the one distance query,
// the tracer's topology (built once per solver by HeatSolver::pathTracer,
// timed here on a fresh tracer) and the tracing and straightening of every
// path. "cached" totals leave the topology out (every request after a
// mesh's first), "uncached" include it. Medians over --reps repetitions,
// each with fresh random ends. One JSON line per (mesh, target count).
//
//   bench_paths MESH... [--reps N] [--threads T]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "heatgeo/geodesic_path.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/io.h"
#include "heatgeo/process_init.h"
#include "bench_timing.h"

namespace {

using bench_timing::Clock;
using bench_timing::median;
using heatgeo::core::Source;

double ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

}  // namespace

int main(int argc, char** argv) {
  heatgeo::core::initProcessThreading();
  std::vector<std::string> meshes;
  int reps = 5;
  unsigned threads = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--reps" && i + 1 < argc) {
      reps = std::stoi(argv[++i]);
    } else if (a == "--threads" && i + 1 < argc) {
      threads = static_cast<unsigned>(std::stoul(argv[++i]));
    } else {
      meshes.push_back(a);
    }
  }
  for (const std::string& path : meshes) {
    const heatgeo::core::Mesh mesh = heatgeo::core::readMeshFile(path).mesh;
    heatgeo::core::PrepareOptions prep;
    prep.threads = threads;
    const auto solver = heatgeo::core::HeatSolver::prepare(mesh, prep);
    const heatgeo::core::QueryOptions q{.threads = threads};
    solver->pathTracer();  // built once here, as by a mesh's first path request
    std::mt19937 rng(7);
    std::uniform_int_distribution<std::uint32_t> vertex(
        0, static_cast<std::uint32_t>(mesh.numVertices() - 1));
    for (int count : {1, 10, 100}) {
      std::vector<double> query, topology, trace, points;
      for (int r = 0; r < reps; ++r) {
        const Source source = Source::atVertex(vertex(rng));
        std::vector<Source> targets;
        for (int k = 0; k < count; ++k) targets.push_back(Source::atVertex(vertex(rng)));
        const auto t0 = Clock::now();
        const std::vector<double> field = solver->distance(std::span<const Source>(&source, 1), q);
        const auto t1 = Clock::now();
        { const heatgeo::core::PathTracer fresh(solver->mesh()); }
        const auto t2 = Clock::now();
        const auto paths = solver->pathTracer().paths(field, source, targets, threads);
        const auto t3 = Clock::now();
        query.push_back(ms(t0, t1));
        topology.push_back(ms(t1, t2));
        trace.push_back(ms(t2, t3));
        double n = 0;
        for (const auto& p : paths) n += p ? static_cast<double>(p->points.size()) : 0;
        points.push_back(n / count);
      }
      std::printf(
          "{\"mesh\":\"%s\",\"vertices\":%zu,\"targets\":%d,\"threads\":%u,\"reps\":%d,"
          "\"query_ms\":%.3f,\"topology_ms\":%.3f,\"trace_ms\":%.3f,\"cached_ms\":%.3f,"
          "\"uncached_ms\":%.3f,\"tracer_bytes\":%zu,\"points_per_path\":%.1f}\n",
          std::filesystem::path(path).filename().c_str(), mesh.numVertices(), count, threads, reps,
          median(query), median(topology), median(trace), median(query) + median(trace),
          median(query) + median(topology) + median(trace), solver->pathTracer().bytesHeld(),
          median(points));
      std::fflush(stdout);
    }
  }
  return 0;
}
