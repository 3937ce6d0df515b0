// gc_cloud: geometry-central's point-cloud heat method (PointCloudHeatSolver,
// Sharp & Crane 2020 Sec. 5, as geometry-central implements it) on clouds
// written by bench_cloud_accuracy, for bench/clouds-peer.sh. Built out of
// tree against a geometry-central source checkout; never linked into heatgeo.
//
//   gc_cloud CASE_DIR...
// Each CASE_DIR holds points.xyz (x y z per line) and sources.txt (one point
// index per line); this writes gc_<i>.txt (one distance per point, for the
// i-th source) and prints one JSON line per case: points, prepare_ms (the
// tufted triangulation and both factorizations) and query_ms (the mean per
// source).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "geometrycentral/pointcloud/point_cloud.h"
#include "geometrycentral/pointcloud/point_cloud_heat_solver.h"
#include "geometrycentral/pointcloud/point_position_geometry.h"

namespace {

using Clock = std::chrono::steady_clock;
using namespace geometrycentral;

double msSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

bool runCase(const std::string& dir) {
  std::vector<Vector3> xyz;
  {
    std::ifstream in(dir + "/points.xyz");
    double x, y, z;
    while (in >> x >> y >> z) xyz.push_back(Vector3{x, y, z});
  }
  std::vector<std::size_t> sources;
  {
    std::ifstream in(dir + "/sources.txt");
    std::size_t s;
    while (in >> s) sources.push_back(s);
  }
  if (xyz.size() < 3 || sources.empty()) {
    std::fprintf(stderr, "%s: no points.xyz or sources.txt\n", dir.c_str());
    return false;
  }
  pointcloud::PointCloud cloud(xyz.size());
  pointcloud::PointData<Vector3> positions(cloud);
  for (std::size_t i = 0; i < xyz.size(); ++i) positions[i] = xyz[i];
  const auto prepare_start = Clock::now();
  pointcloud::PointPositionGeometry geom(cloud, positions);
  pointcloud::PointCloudHeatSolver solver(cloud, geom);
  // The solver factors lazily, on its first query: a throwaway query makes
  // the preparation count as preparation.
  solver.computeDistance(cloud.point(sources[0]));
  const double prepare_ms = msSince(prepare_start);
  double query_ms = 0;
  for (std::size_t k = 0; k < sources.size(); ++k) {
    if (sources[k] >= xyz.size()) {
      std::fprintf(stderr, "%s: source %zu out of range\n", dir.c_str(), sources[k]);
      return false;
    }
    const auto start = Clock::now();
    const pointcloud::PointData<double> d = solver.computeDistance(cloud.point(sources[k]));
    query_ms += msSince(start);
    std::FILE* out = std::fopen((dir + "/gc_" + std::to_string(k) + ".txt").c_str(), "w");
    if (out == nullptr) return false;
    for (std::size_t i = 0; i < xyz.size(); ++i) std::fprintf(out, "%.17g\n", d[i]);
    std::fclose(out);
  }
  std::printf("{\"case\": \"%s\", \"points\": %zu, \"prepare_ms\": %.3f, \"query_ms\": %.3f}\n",
              dir.c_str(), xyz.size(), prepare_ms, query_ms / static_cast<double>(sources.size()));
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: gc_cloud CASE_DIR...\n");
    return 2;
  }
  bool ok = true;
  for (int a = 1; a < argc; ++a) ok = runCase(argv[a]) && ok;
  return ok ? 0 : 1;
}
