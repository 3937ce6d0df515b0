// bench_server_core: the peer measurement for bench/server_load.sh. Writes
// icosphere(level) as a raw mesh file (what the load test uploads) and
// measures the core's own cost on it in this process: prepare time and the
// per-query time of single-source HeatSolver::distance, the baseline the
// server's latency targets are stated against.
//
//   bench_server_core LEVEL OUT_FILE [QUERIES]
//
// prints one JSON object: vertices, faces, prepare_ms, query_ms_p50, query_ms_p99.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <vector>

#include "heatgeo/generators.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/io.h"
#include "heatgeo/process_init.h"

int main(int argc, char** argv) {
  heatgeo::core::initProcessThreading();
  if (argc < 3) {
    std::fprintf(stderr, "usage: bench_server_core LEVEL OUT_FILE [QUERIES]\n");
    return 2;
  }
  using namespace heatgeo::core;
  using Clock = std::chrono::steady_clock;
  const int level = std::atoi(argv[1]);
  const int queries = argc > 3 ? std::atoi(argv[3]) : 30;
  const Mesh mesh = icosphere(level);
  std::ofstream(argv[2], std::ios::binary) << writeMesh(mesh, MeshFormat::kRaw);

  const auto t0 = Clock::now();
  const auto solver = HeatSolver::prepare(mesh);
  const double prepare_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();

  std::mt19937 rng(1);
  std::uniform_int_distribution<std::uint32_t> pick(
      0, static_cast<std::uint32_t>(mesh.numVertices() - 1));
  std::vector<double> ms;
  double sink = 0;
  for (int i = 0; i < queries; ++i) {
    const Source s = Source::atVertex(pick(rng));
    const auto q0 = Clock::now();
    const auto d = solver->distance({&s, 1});
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - q0).count());
    sink += d[0];
  }
  std::sort(ms.begin(), ms.end());
  const auto pct = [&](double p) { return ms[static_cast<std::size_t>(p * (ms.size() - 1))]; };
  std::printf(
      "{\"level\": %d, \"vertices\": %zu, \"faces\": %zu, \"prepare_ms\": %.3f, "
      "\"query_ms_p50\": %.3f, \"query_ms_p99\": %.3f, \"bytes_held\": %zu, \"sink\": %g}\n",
      level, mesh.numVertices(), mesh.numFaces(), prepare_ms, pct(0.5), pct(0.99),
      solver->bytesHeld(), sink);
  return 0;
}
