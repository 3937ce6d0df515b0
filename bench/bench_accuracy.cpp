// bench_accuracy: how close each heat-method variant comes to exact
// geodesics, mesh by mesh (docs/accuracy.md). For every mesh and a few spread source
// vertices it compares, against CGAL's exact Surface_mesh_shortest_path (or
// the analytic distance where one exists):
//   heatgeo default (the server's: auto, intrinsic Delaunay refined, far-field
//   continuation, and heatgeo's exact geodesics where prepare's accuracy check
//   says the heat method misses its bounds), heatgeo refined (intrinsic Delaunay
//   refinement, + continuation), heatgeo iDT flips, heatgeo cotan
//   (+ continuation), the plain heat method (cotan, no continuation),
//   CGAL Heat_method_3 Direct and Intrinsic Delaunay (same t = h²).
// Reported per variant: mean relative error, the 99th percentile and max of
// the absolute error divided by the mesh's geodesic diameter (estimated as the
// largest exact distance from the sources), and the count of non-finite
// values on reachable vertices. One JSON object per (mesh, variant) on stdout.
//
//   bench_accuracy [--sources N] [--slivers F] [--no-slivers] [--cgal-max-vertices N]
//                  [--heatgeo-only] [--default-only] [--truth-cache DIR]
//                  MESH_FILE... [--gen NAME ...] [--subdivided FILE:L ...]
//   --default-only  only the default settings (no slivers either), with their
//       query time: the mesh-list run of bench/accuracy.sh.
//   --truth-cache DIR  keeps CGAL's exact distances in DIR (one file per mesh,
//       vertex count and source) and reads them back on the next run.
//   A mesh that cannot be read, or that CGAL's exact oracle does not take,
//   gives a line {"mesh": ..., "skipped": reason} instead of results.
//   generated: sphere:L (icosphere, great circles), torus:A:B, strip:N (N×N/2000 ... )
//   --subdivided FILE:L  FILE subdivided 1-to-4 L times (flat midpoints, so the
//       surface, and with it every exact distance, is the original's): the
//       truth is CGAL's exact distance on the original at the original vertices
//       (the first vertices of the fine mesh), which makes exact checks possible
//       at sizes where the exact method on the fine mesh would not finish.
// Besides all compared vertices, each line reports the near region (truth at
// most 20% of the diameter) and the far region (at least 60%) on their own.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "exact_geodesics.h"
#include "heatgeo/exact_geodesics.h"
#include "heatgeo/generators.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/io.h"
#include "heatgeo/process_init.h"

namespace {

using heatgeo::cgal_oracle::CgalHeatMethod;
using heatgeo::cgal_oracle::ExactGeodesics;
using namespace heatgeo::core;

struct Case {
  std::string name;
  Mesh mesh;
  // Analytic distance from vertex s to every vertex, when one exists.
  std::function<std::vector<double>(const Mesh&, std::uint32_t)> analytic;
  // --subdivided: the original mesh, exact distances taken on it.
  std::optional<Mesh> coarse;
};

struct Acc {
  std::vector<double> rel, abs;
  std::size_t nonfinite = 0;
  double diameter = 0;
};

struct Regions {
  Acc all, near, far;
};

void add(Acc& acc, double d, double e) {
  if (!std::isfinite(d)) {
    ++acc.nonfinite;
    return;
  }
  const double err = std::abs(d - e);
  acc.abs.push_back(err);
  if (e > 0) acc.rel.push_back(err / e);
}

// `exact` may be shorter than `d` (--subdivided: truth at the original
// vertices only); NaN or +inf truth is not compared.
void accumulate(Regions& acc, const std::vector<double>& d, const std::vector<double>& exact) {
  double diameter = 0;
  for (double e : exact) {
    if (std::isfinite(e)) diameter = std::max(diameter, e);
  }
  for (Acc* a : {&acc.all, &acc.near, &acc.far}) a->diameter = std::max(a->diameter, diameter);
  for (std::size_t v = 0; v < exact.size(); ++v) {
    const double e = exact[v];
    if (!std::isfinite(e)) continue;
    add(acc.all, d[v], e);
    if (e <= 0.2 * diameter) add(acc.near, d[v], e);
    if (e >= 0.6 * diameter) add(acc.far, d[v], e);
  }
}

double mean(const std::vector<double>& v) {
  double sum = 0;
  for (double x : v) sum += x;
  return v.empty() ? NAN : sum / static_cast<double>(v.size());
}

double maxOf(const std::vector<double>& v) {
  return v.empty() ? NAN : *std::max_element(v.begin(), v.end());
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

std::vector<double> greatCircles(const Mesh& m, std::uint32_t s) {
  std::vector<double> out(m.numVertices());
  const Vec3& p = m.vertices[s];
  const double r = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
  for (std::size_t v = 0; v < out.size(); ++v) {
    const Vec3& q = m.vertices[v];
    const double rq = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
    const double c = (p[0] * q[0] + p[1] * q[1] + p[2] * q[2]) / (r * rq);
    out[v] = r * std::acos(std::clamp(c, -1.0, 1.0));
  }
  return out;
}

std::vector<double> planar(const Mesh& m, std::uint32_t s) {
  std::vector<double> out(m.numVertices());
  for (std::size_t v = 0; v < out.size(); ++v) {
    out[v] = std::hypot(m.vertices[v][0] - m.vertices[s][0], m.vertices[v][1] - m.vertices[s][1]);
  }
  return out;
}

// JSON has no NaN or infinity: those are written as null.
std::string json(double x) {
  if (!std::isfinite(x)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

struct Settings {
  int num_sources = 3;
  double sliver_fraction = 0.5;
  bool slivers = true;
  bool heatgeo_only = false;
  bool default_only = false;
  std::string truth_cache;  // empty: no cache
  std::size_t exact_max = 60000;
  std::size_t cgal_max = 800000;  // CGAL's heat method above this takes minutes to prepare
};

// JSON string contents: quotes, backslashes and control characters escaped.
std::string jsonText(const std::string& text) {
  std::string out;
  for (char ch : text) {
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (static_cast<unsigned char>(ch) < 0x20) {
      out += ' ';
    } else {
      out += ch;
    }
  }
  return out;
}

void printSkipped(const std::string& mesh, const std::string& reason) {
  std::fprintf(stderr, "%s: skipped: %s\n", mesh.c_str(), reason.c_str());
  std::printf("{\"mesh\":\"%s\",\"skipped\":\"%s\"}\n", jsonText(mesh).c_str(),
              jsonText(reason).c_str());
  std::fflush(stdout);
}

// A --gen spec as a case; false for an unknown generator.
bool addGenerated(const std::string& g, std::vector<Case>& cases) {
  if (g.rfind("sphere:", 0) == 0) {
    const int level = std::atoi(g.c_str() + 7);
    cases.push_back({"icosphere" + std::to_string(level), icosphere(level), greatCircles, {}});
  } else if (g.rfind("strip:", 0) == 0) {
    // A 2000:1 strip, N cells along its width.
    const int n = std::atoi(g.c_str() + 6);
    cases.push_back(
        {"strip2000x1-" + std::to_string(n), grid(2000 * n, n, 2000.0, 1.0), planar, {}});
  } else if (g.rfind("torus:", 0) == 0) {
    int a1 = 64, b1 = 32;
    std::sscanf(g.c_str() + 6, "%d:%d", &a1, &b1);
    cases.push_back(
        {"torus" + std::to_string(a1) + "x" + std::to_string(b1), torus(a1, b1), {}, {}});
  } else {
    return false;
  }
  return true;
}

// The mesh files and generators named on the command line, then a
// sliver-heavy version of every file and torus (not of the analytic or
// subdivided cases, whose truth would no longer hold for the new vertices).
std::vector<Case> parseCases(int argc, char** argv, Settings& st) {
  std::vector<Case> cases;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--sources" && i + 1 < argc) {
      st.num_sources = std::atoi(argv[++i]);
    } else if (a == "--slivers" && i + 1 < argc) {
      st.sliver_fraction = std::atof(argv[++i]);
    } else if (a == "--no-slivers") {
      st.slivers = false;
    } else if (a == "--heatgeo-only") {
      st.heatgeo_only = true;
    } else if (a == "--default-only") {
      st.default_only = true;
      st.slivers = false;
    } else if (a == "--truth-cache" && i + 1 < argc) {
      st.truth_cache = argv[++i];
    } else if (a == "--exact-max-vertices" && i + 1 < argc) {
      st.exact_max = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--cgal-max-vertices" && i + 1 < argc) {
      st.cgal_max = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--subdivided" && i + 1 < argc) {
      const std::string spec = argv[++i];
      const auto colon = spec.find_last_of(':');
      const std::string file = spec.substr(0, colon);
      const int levels = colon == std::string::npos ? 1 : std::atoi(spec.c_str() + colon + 1);
      Mesh coarse = readMeshFile(file).mesh;
      Mesh fine = coarse;
      for (int l = 0; l < levels; ++l) fine = subdivide(fine);
      const std::string name =
          file.substr(file.find_last_of('/') + 1) + "/s" + std::to_string(levels);
      cases.push_back({name, std::move(fine), {}, std::move(coarse)});
    } else if (a == "--gen" && i + 1 < argc) {
      const std::string g = argv[++i];
      if (!addGenerated(g, cases)) {
        std::fprintf(stderr, "unknown generator %s\n", g.c_str());
        std::exit(2);
      }
    } else {
      const std::string name = a.substr(a.find_last_of('/') + 1);
      try {
        cases.push_back({name, readMeshFile(a).mesh, {}, {}});
      } catch (const std::exception& e) {
        printSkipped(name, std::string("unreadable: ") + e.what());
      }
    }
  }
  const std::size_t base_count = cases.size();
  for (std::size_t c = 0; c < base_count && st.slivers; ++c) {
    if (cases[c].analytic || cases[c].coarse) continue;
    cases.push_back(
        {cases[c].name + "+slivers", addSlivers(cases[c].mesh, st.sliver_fraction, 7), {}, {}});
  }
  return cases;
}

// The true distances from each source: analytic, or CGAL's exact geodesics
// on the case's truth mesh.
// With a cache directory, each source's exact distances are read from (or
// written to) a file of raw doubles named by mesh, vertex count and source.
std::vector<std::vector<double>> truthFor(const Case& c, const Mesh& truth_mesh,
                                          const std::vector<std::uint32_t>& sources,
                                          const std::string& cache) {
  std::vector<std::vector<double>> exact;
  std::optional<ExactGeodesics> oracle;
  const std::size_t n = truth_mesh.numVertices();
  for (std::uint32_t s : sources) {
    if (c.analytic) {
      exact.push_back(c.analytic(c.mesh, s));
      continue;
    }
    const std::string file = cache.empty() ? std::string()
                                           : cache + "/" + c.name + "." + std::to_string(n) + "." +
                                                 std::to_string(s) + ".f64";
    std::vector<double> d(n);
    std::error_code missing;
    if (!file.empty() && std::filesystem::file_size(file, missing) == n * sizeof(double)) {
      std::ifstream(file, std::ios::binary)
          .read(reinterpret_cast<char*>(d.data()),
                static_cast<std::streamsize>(n * sizeof(double)));
      exact.push_back(std::move(d));
      continue;
    }
    if (!oracle) oracle.emplace(truth_mesh);
    const Source src = Source::atVertex(s);
    d = oracle->distances(std::span<const Source>(&src, 1));
    if (!file.empty()) {
      std::filesystem::create_directories(cache);
      std::ofstream(file, std::ios::binary)
          .write(reinterpret_cast<const char*>(d.data()),
                 static_cast<std::streamsize>(d.size() * sizeof(double)));
    }
    exact.push_back(std::move(d));
  }
  return exact;
}

// A method to measure: make() prepares it (filling the stats where it has
// them) and returns its query. Each is prepared, run from every source and
// released before the next one, so that the largest meshes fit in memory.
using Query = std::function<std::vector<double>(std::uint32_t)>;
struct Variant {
  std::string name;
  std::function<Query(PrepareStats&)> make;
};

std::vector<Variant> variantsFor(const Mesh& mesh, const Settings& st) {
  auto heatgeo = [&mesh](PrepareOptions opt) {
    return [&mesh, opt](PrepareStats& stats) -> Query {
      std::shared_ptr<const HeatSolver> solver = HeatSolver::prepare(mesh, opt);
      stats = solver->stats();
      if (stats.accuracy.checked && !stats.accuracy.within_bounds) {
        // What the server's method "auto" answers with on such a mesh.
        auto exact = std::make_shared<const heatgeo::core::ExactGeodesics>(mesh);
        return [exact](std::uint32_t s) {
          const Source src = Source::atVertex(s);
          return exact->distance(std::span<const Source>(&src, 1));
        };
      }
      return [solver](std::uint32_t s) {
        const Source src = Source::atVertex(s);
        return solver->distance(std::span<const Source>(&src, 1));
      };
    };
  };
  // The server's default: auto (flips, refined where many faces are bad),
  // far-field continuation, and exact geodesics where the check says the
  // heat method misses its bounds.
  PrepareOptions def;
  def.check_accuracy = true;
  PrepareOptions flips_opt;
  flips_opt.laplacian = LaplacianKind::kIntrinsicDelaunay;
  PrepareOptions refined_opt;  // intrinsic Delaunay refinement, its default bounds
  refined_opt.laplacian = LaplacianKind::kIntrinsicDelaunayRefined;
  // Bounds to try (REFINE_ANGLE degrees, REFINE_SIZE × h, REFINE_BUDGET × n),
  // and REFINE_TIME, the m of its t = m·(refined mean edge)² (0.15 m on an
  // input of under 50k vertices, where X comes from log u): where the error
  // is the method's smoothing (elephant-with-holes) a smaller m gains, where
  // it is the mesh's (sphere966, blobby_3cc) it loses (docs/accuracy.md).
  if (const char* a = std::getenv("REFINE_ANGLE")) refined_opt.refine_min_angle = std::atof(a);
  if (const char* z = std::getenv("REFINE_SIZE")) refined_opt.refine_size = std::atof(z);
  if (const char* b = std::getenv("REFINE_BUDGET")) refined_opt.refine_budget = std::atof(b);
  if (const char* m = std::getenv("REFINE_TIME")) refined_opt.time_factor = std::atof(m);
  PrepareOptions cotan_opt;
  cotan_opt.laplacian = LaplacianKind::kCotan;
  PrepareOptions plain_opt = cotan_opt;  // the plain method of the paper
  plain_opt.far_field = false;
  std::vector<Variant> variants;
  variants.push_back({"heatgeo default", heatgeo(def)});
  if (st.default_only) return variants;
  variants.push_back({"heatgeo refined", heatgeo(refined_opt)});
  variants.push_back({"heatgeo iDT flips", heatgeo(flips_opt)});
  variants.push_back({"heatgeo cotan", heatgeo(cotan_opt)});
  variants.push_back({"plain heat method", heatgeo(plain_opt)});
  auto cgal = [&mesh](CgalHeatMethod::Mode mode) {
    return [&mesh, mode](PrepareStats&) -> Query {
      auto method = std::make_shared<CgalHeatMethod>(mesh, mode);
      return [method](std::uint32_t s) {
        return method->distances(std::span<const std::uint32_t>(&s, 1));
      };
    };
  };
  if (!st.heatgeo_only && mesh.numVertices() <= st.cgal_max) {
    variants.push_back({"CGAL direct", cgal(CgalHeatMethod::Mode::kDirect)});
    variants.push_back({"CGAL intrinsic Delaunay", cgal(CgalHeatMethod::Mode::kIntrinsicDelaunay)});
  }
  return variants;
}

void printResult(const Case& c, const Variant& var, const PrepareStats& stats, const Regions& acc,
                 double query_ms) {
  const double diam = acc.all.diameter;
  std::printf(
      "{\"mesh\":\"%s\",\"vertices\":%zu,\"variant\":\"%s\",\"truth\":\"%s\","
      "\"compared\":%zu,\"mean_rel\":%s,\"p99_abs_over_diam\":%s,\"max_abs_over_diam\":%s,"
      "\"nonfinite\":%zu,\"flips\":%zu,\"inserted\":%zu,\"refined\":%s,\"prepare_ms\":%s,"
      "\"near_mean_rel\":%s,\"near_max_abs_over_diam\":%s,"
      "\"far_mean_rel\":%s,\"far_max_abs_over_diam\":%s,\"query_ms\":%s,"
      "\"method\":\"%s\",\"checked\":%s,\"check_mean_rel\":%s,\"check_max_abs\":%s,"
      "\"check_ms\":%s}\n",
      c.name.c_str(), c.mesh.numVertices(), var.name.c_str(),
      c.analytic ? "analytic" : (c.coarse ? "exact on the original" : "exact"),
      acc.all.abs.size() + acc.all.nonfinite, json(mean(acc.all.rel)).c_str(),
      json(percentile(acc.all.abs, 0.99) / diam).c_str(), json(maxOf(acc.all.abs) / diam).c_str(),
      acc.all.nonfinite, stats.flips, stats.inserted_vertices,
      stats.laplacian == LaplacianKind::kIntrinsicDelaunayRefined ? "true" : "false",
      json(stats.prepare_ms).c_str(), json(mean(acc.near.rel)).c_str(),
      json(maxOf(acc.near.abs) / diam).c_str(), json(mean(acc.far.rel)).c_str(),
      json(maxOf(acc.far.abs) / diam).c_str(), json(query_ms).c_str(),
      stats.accuracy.checked && !stats.accuracy.within_bounds ? "exact" : "heat",
      stats.accuracy.checked ? "true" : "false", json(stats.accuracy.mean_relative_error).c_str(),
      json(stats.accuracy.max_error).c_str(), json(stats.accuracy.ms).c_str());
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  heatgeo::core::initProcessThreading();
  Settings st;
  const std::vector<Case> cases = parseCases(argc, argv, st);
  for (const Case& c : cases) {
    // Where the truth is computed, and on how many (leading) vertices.
    const Mesh& truth_mesh = c.coarse ? *c.coarse : c.mesh;
    const std::size_t truth_n = truth_mesh.numVertices();
    if (!c.analytic && truth_n > st.exact_max) {
      std::fprintf(stderr, "%s: %zu vertices, over --exact-max-vertices: skipped\n", c.name.c_str(),
                   truth_n);
      continue;
    }
    std::vector<std::uint32_t> sources;  // spread over the vertices with truth
    for (int s = 0; s < st.num_sources; ++s) {
      sources.push_back(
          static_cast<std::uint32_t>((truth_n - 1) * (2 * s + 1) / (2 * st.num_sources)));
    }
    std::vector<std::vector<double>> exact;
    try {
      exact = truthFor(c, truth_mesh, sources, st.truth_cache);
    } catch (const std::exception& e) {
      printSkipped(c.name, std::string("no exact distances: ") + e.what());
      continue;
    }
    for (const Variant& var : variantsFor(c.mesh, st)) {
      PrepareStats stats;
      Query run;
      try {
        run = var.make(stats);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: %s failed: %s\n", c.name.c_str(), var.name.c_str(), e.what());
        continue;
      }
      Regions acc;
      std::vector<double> query_ms;  // per source; the median is reported
      for (std::size_t k = 0; k < sources.size(); ++k) {
        const auto start = std::chrono::steady_clock::now();
        const std::vector<double> d = run(sources[k]);
        query_ms.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                .count());
        accumulate(acc, d, exact[k]);
      }
      run = nullptr;  // releases the prepared method
      printResult(c, var, stats, acc, percentile(query_ms, 0.5));
    }
  }
  return 0;
}
