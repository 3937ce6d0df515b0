// bench_table: distance tables and closest points on one mesh, beside our
// own single query and CGAL Heat_method_3's per-query time in the same run.
//
//   bench_table MESH [options]   one JSON line on stdout
//     --rows LIST      table sizes (square: the sources are the targets), default 64,256
//     --chunks LIST    rows per distanceTable tried at the largest size, default 8,16,32,64
//     --chunk N        rows per distanceTable for the --rows runs (default 64, the server's)
//     --reps N         repetitions of each table (median), default 3
//     --queries N      single queries, ours and CGAL's (median), default 7
//     --points N       closest-point queries per locator, default 20000
//     --no-cgal        skip CGAL
//     --threads N      thread budget (default: every core)
//
// Tables are solved as the server's /table solves them: chunks of rows
// through distanceTable, each row read off at the targets only. Closest points:
// SurfaceLocator (Embree BVH) beside a nanoflann kd-tree over face centroids
// searched exactly (nearest centroid, then every centroid within that face's
// distance plus the largest centroid-to-corner radius).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nanoflann.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "exact_geodesics.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/io.h"
#include "heatgeo/process_init.h"
#include "heatgeo/surface_locator.h"
#include "bench_timing.h"

namespace {

using heatgeo::core::HeatSolver;
using heatgeo::core::Mesh;
using heatgeo::core::Source;
using heatgeo::core::Vec3;
using bench_timing::Clock;
using bench_timing::median;
using bench_timing::msSince;

std::vector<std::size_t> parseList(const std::string& s) {
  std::vector<std::size_t> out;
  std::stringstream in(s);
  for (std::string part; std::getline(in, part, ',');) out.push_back(std::stoul(part));
  return out;
}

struct Options {
  std::string mesh;
  std::vector<std::size_t> rows{64, 256};
  std::vector<std::size_t> chunks{8, 16, 32, 64};
  std::size_t chunk = 64;
  int reps = 3;
  int queries = 7;
  std::size_t points = 20000;
  bool cgal = true;
  unsigned threads = 0;
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error(a + " needs a value");
      return argv[++i];
    };
    if (a == "--rows")
      o.rows = parseList(next());
    else if (a == "--chunks")
      o.chunks = parseList(next());
    else if (a == "--chunk")
      o.chunk = std::stoul(next());
    else if (a == "--reps")
      o.reps = std::stoi(next());
    else if (a == "--queries")
      o.queries = std::stoi(next());
    else if (a == "--points")
      o.points = std::stoul(next());
    else if (a == "--no-cgal")
      o.cgal = false;
    else if (a == "--threads")
      o.threads = static_cast<unsigned>(std::stoul(next()));
    else if (o.mesh.empty())
      o.mesh = a;
    else
      throw std::runtime_error("unknown argument " + a);
  }
  if (o.mesh.empty()) throw std::runtime_error("usage: bench_table MESH [options]");
  return o;
}

// One square table of `sources`, `chunk` rows a distanceTable, as the
// server solves it; returns ms.
double timeTable(const HeatSolver& solver, const std::vector<std::uint32_t>& sources,
                 std::size_t chunk, unsigned threads) {
  std::vector<Source> targets;
  for (std::uint32_t v : sources) targets.push_back(Source::atVertex(v));
  const auto start = Clock::now();
  std::vector<float> row(sources.size());
  double sink = 0;
  for (std::size_t begin = 0; begin < sources.size(); begin += chunk) {
    std::vector<std::vector<Source>> sets;
    for (std::size_t i = begin; i < std::min(sources.size(), begin + chunk); ++i) {
      sets.push_back({Source::atVertex(sources[i])});
    }
    const std::vector<double> values = solver.distanceTable(sets, targets, {.threads = threads});
    for (std::size_t r = 0; r < sets.size(); ++r) {
      for (std::size_t c = 0; c < targets.size(); ++c) {
        row[c] = static_cast<float>(values[r * targets.size() + c]);
      }
      sink += row[0];
    }
  }
  const double ms = msSince(start);
  if (sink < 0) std::fprintf(stderr, "?");  // keeps the read-out
  return ms;
}

// The median of `count` single queries from the first sources, in ms.
double timeSingles(const HeatSolver& solver, const std::vector<std::uint32_t>& sources, int count,
                   unsigned threads) {
  std::vector<double> times;
  for (int q = 0; q < count; ++q) {
    const Source s = Source::atVertex(sources[static_cast<std::size_t>(q) % sources.size()]);
    const auto start = Clock::now();
    (void)solver.distance(std::span(&s, 1), {.threads = threads});
    times.push_back(msSince(start));
  }
  return median(times);
}

// Face centroids for nanoflann.
struct Centroids {
  std::vector<Vec3> c;
  std::size_t kdtree_get_point_count() const { return c.size(); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return c[i][d]; }
  template <class B>
  bool kdtree_get_bbox(B&) const {
    return false;
  }
};
using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Centroids>,
                                                   Centroids, 3, std::uint32_t>;

double faceDistance(const Mesh& m, std::uint32_t f, const Vec3& p) {
  const auto& t = m.faces[f];
  const auto w =
      heatgeo::core::closestOnTriangle(p, m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]);
  double d2 = 0;
  for (int k = 0; k < 3; ++k) {
    const double x =
        w[0] * m.vertices[t[0]][k] + w[1] * m.vertices[t[1]][k] + w[2] * m.vertices[t[2]][k] - p[k];
    d2 += x * x;
  }
  return std::sqrt(d2);
}

// Query points: `near` ones within 1% of the bounding box's diagonal of a
// random vertex (snapping a click or a sample to the surface), else uniform
// in the box grown by a fifth on each side.
std::vector<Vec3> queryPoints(const Mesh& mesh, std::size_t count, bool near) {
  std::mt19937 rng(3);
  const auto box = heatgeo::core::boundingBox(mesh);
  double diagonal = 0;
  for (int k = 0; k < 3; ++k) diagonal += std::pow(box.max[k] - box.min[k], 2);
  diagonal = std::sqrt(diagonal);
  std::uniform_int_distribution<std::size_t> vertex(0, mesh.numVertices() - 1);
  std::uniform_real_distribution<double> jitter(-0.01 * diagonal, 0.01 * diagonal);
  std::vector<Vec3> points(count);
  for (auto& p : points) {
    const Vec3& v = mesh.vertices[vertex(rng)];
    for (int k = 0; k < 3; ++k) {
      const double span = box.max[k] - box.min[k];
      p[k] = near ? v[k] + jitter(rng)
                  : std::uniform_real_distribution<double>(box.min[k] - 0.2 * span,
                                                           box.max[k] + 0.2 * span)(rng);
    }
  }
  return points;
}

void benchLocators(const Mesh& mesh, std::size_t count, bool near, std::string& json) {
  const std::vector<Vec3> points = queryPoints(mesh, count, near);
  auto start = Clock::now();
  const heatgeo::core::SurfaceLocator locator(mesh, 1);
  const double embree_build = msSince(start);
  start = Clock::now();
  const auto found = locator.closest(points, 1);
  const double embree_us = 1000 * msSince(start) / static_cast<double>(count);

  start = Clock::now();
  Centroids cents;
  cents.c.resize(mesh.faces.size());
  double radius = 0;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& t = mesh.faces[f];
    for (int k = 0; k < 3; ++k) {
      cents.c[f][k] =
          (mesh.vertices[t[0]][k] + mesh.vertices[t[1]][k] + mesh.vertices[t[2]][k]) / 3;
    }
    for (int i = 0; i < 3; ++i) {
      double d2 = 0;
      for (int k = 0; k < 3; ++k) d2 += std::pow(mesh.vertices[t[i]][k] - cents.c[f][k], 2);
      radius = std::max(radius, std::sqrt(d2));
    }
  }
  KdTree tree(3, cents, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  tree.buildIndex();
  const double kd_build = msSince(start);
  start = Clock::now();
  std::size_t mismatches = 0, candidates = 0;
  std::vector<std::pair<std::uint32_t, double>> matches;
  for (std::size_t i = 0; i < count; ++i) {
    std::uint32_t idx = 0;
    double d2 = 0;
    tree.knnSearch(points[i].data(), 1, &idx, &d2);
    double best = faceDistance(mesh, idx, points[i]);
    const double r = best + radius;
    tree.radiusSearch(points[i].data(), r * r, matches, nanoflann::SearchParams(32, 0, false));
    candidates += matches.size();
    for (const auto& [f, unused] : matches) best = std::min(best, faceDistance(mesh, f, points[i]));
    if (std::abs(best - found[i].distance) > 1e-12 * (1 + best)) ++mismatches;
  }
  const double kd_us = 1000 * msSince(start) / static_cast<double>(count);
  const std::size_t kd_bytes = tree.usedMemory(tree) + cents.c.size() * sizeof(Vec3);
  char buf[640];
  std::snprintf(buf, sizeof buf,
                ",\"%s\":{\"points\":%zu,\"embree\":{\"build_ms\":%.3f,\"query_us\":%.3f,"
                "\"bytes\":%zu},\"nanoflann\":{\"build_ms\":%.3f,\"query_us\":%.3f,\"bytes\":%zu,"
                "\"mean_candidates\":%.1f},\"mismatches\":%zu}",
                near ? "locator_near" : "locator", count, embree_build, embree_us,
                locator.bytesHeld(), kd_build, kd_us, kd_bytes,
                static_cast<double>(candidates) / static_cast<double>(count), mismatches);
  json += buf;
}

}  // namespace

int main(int argc, char** argv) try {
  heatgeo::core::initProcessThreading();
  const Options o = parse(argc, argv);
  const Mesh mesh = heatgeo::core::readMeshFile(o.mesh).mesh;
  const std::string name = o.mesh.substr(o.mesh.find_last_of('/') + 1);
  std::fprintf(stderr, "[bench_table] %s: prepare\n", name.c_str());
  heatgeo::core::PrepareOptions prepare_options;
  prepare_options.threads = o.threads;
  const auto solver = HeatSolver::prepare(mesh, prepare_options);
  const unsigned threads = solver->stats().threads;
  std::mt19937 rng(1);
  std::uniform_int_distribution<std::uint32_t> pick(
      0, static_cast<std::uint32_t>(mesh.numVertices() - 1));
  const std::size_t most = *std::max_element(o.rows.begin(), o.rows.end());
  std::vector<std::uint32_t> sources(most);
  for (auto& s : sources) s = pick(rng);

  std::vector<double> single;
  for (int q = -1; q < o.queries; ++q) {
    const Source s = Source::atVertex(sources[static_cast<std::size_t>(std::max(q, 0))]);
    const auto start = Clock::now();
    (void)solver->distance(std::span(&s, 1), {.threads = threads});
    if (q >= 0) single.push_back(msSince(start));
  }
  const double single_ms = median(single);
  char buf[512];
  std::string json;
  std::snprintf(
      buf, sizeof buf,
      "{\"mesh\":\"%s\",\"vertices\":%zu,\"faces\":%zu,\"threads\":%u,\"prepare_ms\":%.1f,"
      "\"locator_ms\":%.2f,\"bytes_held\":%zu,\"single_query_ms\":%.3f",
      name.c_str(), mesh.numVertices(), mesh.numFaces(), threads, solver->stats().prepare_ms,
      solver->stats().locator_ms, solver->bytesHeld(), single_ms);
  json += buf;
  double cgal_ms = NAN;
  if (o.cgal) {
    std::fprintf(stderr, "[bench_table] %s: CGAL Heat_method_3\n", name.c_str());
    heatgeo::cgal_oracle::CgalHeatMethod cgal(mesh,
                                              heatgeo::cgal_oracle::CgalHeatMethod::Mode::kDirect);
    std::vector<double> times;
    for (int q = -1; q < o.queries; ++q) {
      const std::uint32_t s = sources[static_cast<std::size_t>(std::max(q, 0))];
      const auto start = Clock::now();
      (void)cgal.distances(std::span(&s, 1));
      if (q >= 0) times.push_back(msSince(start));
    }
    cgal_ms = median(times);
    std::snprintf(buf, sizeof buf, ",\"cgal_query_ms\":%.3f", cgal_ms);
    json += buf;
  }
  json += ",\"tables\":[";
  for (std::size_t k = 0; k < o.rows.size(); ++k) {
    std::fprintf(stderr, "[bench_table] %s: %zu x %zu table\n", name.c_str(), o.rows[k], o.rows[k]);
    const std::vector<std::uint32_t> rows(sources.begin(), sources.begin() + o.rows[k]);
    // Each repetition's table against single queries timed just before it,
    // so that both meet the same load on a shared machine.
    std::vector<double> per_rows, ratios;
    for (int r = 0; r < o.reps; ++r) {
      const double alone = timeSingles(*solver, sources, 3, threads);
      const double per_row =
          timeTable(*solver, rows, o.chunk, threads) / static_cast<double>(rows.size());
      per_rows.push_back(per_row);
      ratios.push_back(per_row / alone);
    }
    const double per_row = median(per_rows);
    std::snprintf(buf, sizeof buf,
                  "%s{\"rows\":%zu,\"chunk\":%zu,\"per_row_ms\":%.3f,\"ratio_to_single\":%.3f",
                  k ? "," : "", rows.size(), o.chunk, per_row, median(ratios));
    json += buf;
    if (std::isfinite(cgal_ms)) {
      std::snprintf(buf, sizeof buf, ",\"ratio_to_cgal\":%.3f", per_row / cgal_ms);
      json += buf;
    }
    json += "}";
  }
  json += "],\"chunks\":[";
  for (std::size_t k = 0; k < o.chunks.size(); ++k) {
    std::fprintf(stderr, "[bench_table] %s: chunk %zu\n", name.c_str(), o.chunks[k]);
    std::vector<double> ms;
    for (int r = 0; r < o.reps; ++r)
      ms.push_back(timeTable(*solver, sources, o.chunks[k], threads));
    std::snprintf(buf, sizeof buf, "%s{\"rows\":%zu,\"chunk\":%zu,\"per_row_ms\":%.3f}",
                  k ? "," : "", sources.size(), o.chunks[k],
                  median(ms) / static_cast<double>(sources.size()));
    json += buf;
  }
  json += "]";
  std::fprintf(stderr, "[bench_table] %s: closest points\n", name.c_str());
  benchLocators(mesh, o.points, false, json);
  benchLocators(mesh, o.points, true, json);
  std::printf("%s}\n", json.c_str());
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "bench_table: %s\n", e.what());
  return 1;
}
