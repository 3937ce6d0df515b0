// bench_accuracy: how close each heat-method variant comes to exact
// geodesics, mesh by mesh (issue 5). For every mesh and a few spread source
// vertices it compares, against CGAL's exact Surface_mesh_shortest_path (or
// the analytic distance where one exists):
//   heatgeo default (intrinsic Delaunay + far-field continuation), heatgeo
//   cotan (+ continuation), the plain heat method (cotan, no continuation),
//   CGAL Heat_method_3 Direct and Intrinsic Delaunay (same t = h²).
// Reported per variant: mean relative error, the 99th percentile and max of
// the absolute error divided by the mesh's geodesic diameter (estimated as the
// largest exact distance from the sources), and the count of non-finite
// values on reachable vertices. One JSON object per (mesh, variant) on stdout.
//
//   bench_accuracy [--sources N] [--slivers F] MESH_FILE... [--gen NAME ...]
//   generated: sphere:L (icosphere, great circles), torus:A:B, strip:N (N×N/2000 ... )
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "exact_geodesics.h"
#include "heatgeo/generators.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/io.h"

namespace {

using heatgeo::cgal_oracle::CgalHeatMethod;
using heatgeo::cgal_oracle::ExactGeodesics;
using namespace heatgeo::core;

struct Case {
  std::string name;
  Mesh mesh;
  // Analytic distance from vertex s to every vertex, when one exists.
  std::function<std::vector<double>(const Mesh&, std::uint32_t)> analytic;
};

struct Acc {
  std::vector<double> rel, abs;
  std::size_t nonfinite = 0;
  double diameter = 0;
};

void accumulate(Acc& acc, const std::vector<double>& d, const std::vector<double>& exact) {
  for (std::size_t v = 0; v < exact.size(); ++v) {
    if (!std::isfinite(exact[v])) continue;
    acc.diameter = std::max(acc.diameter, exact[v]);
    if (!std::isfinite(d[v])) {
      ++acc.nonfinite;
      continue;
    }
    const double err = std::abs(d[v] - exact[v]);
    acc.abs.push_back(err);
    if (exact[v] > 0) acc.rel.push_back(err / exact[v]);
  }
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

}  // namespace

int main(int argc, char** argv) {
  int num_sources = 3;
  double sliver_fraction = 0.5;
  std::size_t exact_max = 60000;
  std::vector<Case> cases;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--sources" && i + 1 < argc) {
      num_sources = std::atoi(argv[++i]);
    } else if (a == "--slivers" && i + 1 < argc) {
      sliver_fraction = std::atof(argv[++i]);
    } else if (a == "--exact-max-vertices" && i + 1 < argc) {
      exact_max = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--gen" && i + 1 < argc) {
      const std::string g = argv[++i];
      if (g.rfind("sphere:", 0) == 0) {
        const int level = std::atoi(g.c_str() + 7);
        cases.push_back({"icosphere" + std::to_string(level), icosphere(level), greatCircles});
      } else if (g.rfind("strip:", 0) == 0) {
        // A 2000:1 strip, N cells along its width.
        const int n = std::atoi(g.c_str() + 6);
        cases.push_back(
            {"strip2000x1-" + std::to_string(n), grid(2000 * n, n, 2000.0, 1.0), planar});
      } else if (g.rfind("torus:", 0) == 0) {
        int a1 = 64, b1 = 32;
        std::sscanf(g.c_str() + 6, "%d:%d", &a1, &b1);
        cases.push_back(
            {"torus" + std::to_string(a1) + "x" + std::to_string(b1), torus(a1, b1), {}});
      } else {
        std::fprintf(stderr, "unknown generator %s\n", g.c_str());
        return 2;
      }
    } else {
      const std::string name = a.substr(a.find_last_of('/') + 1);
      cases.push_back({name, readMeshFile(a).mesh, {}});
    }
  }
  // Sliver-heavy versions of every file and torus (not of the analytic cases,
  // whose truth would no longer hold exactly for the inserted vertices).
  const std::size_t base_count = cases.size();
  for (std::size_t c = 0; c < base_count; ++c) {
    if (cases[c].analytic) continue;
    cases.push_back(
        {cases[c].name + "+slivers", addSlivers(cases[c].mesh, sliver_fraction, 7), {}});
  }

  for (const Case& c : cases) {
    const Mesh& mesh = c.mesh;
    const std::size_t n = mesh.numVertices();
    if (!c.analytic && n > exact_max) {
      std::fprintf(stderr, "%s: %zu vertices, over --exact-max-vertices: skipped\n", c.name.c_str(),
                   n);
      continue;
    }
    std::vector<std::uint32_t> sources;
    for (int s = 0; s < num_sources; ++s) {
      sources.push_back(static_cast<std::uint32_t>((n - 1) * (2 * s + 1) / (2 * num_sources)));
    }
    std::vector<std::vector<double>> exact;
    std::optional<ExactGeodesics> oracle;
    if (!c.analytic) oracle.emplace(mesh);
    for (std::uint32_t s : sources) {
      if (c.analytic) {
        exact.push_back(c.analytic(mesh, s));
      } else {
        const Source src = Source::atVertex(s);
        exact.push_back(oracle->distances(std::span<const Source>(&src, 1)));
      }
    }
    struct Variant {
      std::string name;
      std::function<std::vector<double>(std::uint32_t)> run;
      std::size_t flips = 0;
    };
    std::vector<Variant> variants;
    PrepareOptions def;  // intrinsic Delaunay with the far-field continuation
    auto hg_default = HeatSolver::prepare(mesh, def);
    PrepareOptions cotan_opt;
    cotan_opt.laplacian = LaplacianKind::kCotan;
    auto hg_cotan = HeatSolver::prepare(mesh, cotan_opt);
    PrepareOptions plain_opt = cotan_opt;  // the plain method of the paper
    plain_opt.far_field = false;
    auto hg_plain = HeatSolver::prepare(mesh, plain_opt);
    auto single = [](const std::shared_ptr<const HeatSolver>& solver) {
      return [solver](std::uint32_t s) {
        const Source src = Source::atVertex(s);
        return solver->distance(std::span<const Source>(&src, 1));
      };
    };
    variants.push_back({"heatgeo default", single(hg_default), hg_default->stats().flips});
    variants.push_back({"heatgeo cotan", single(hg_cotan), 0});
    variants.push_back({"plain heat method", single(hg_plain), 0});
    std::optional<CgalHeatMethod> cgal_direct, cgal_idt;
    try {
      cgal_direct.emplace(mesh, CgalHeatMethod::Mode::kDirect);
      variants.push_back({"CGAL direct",
                          [&](std::uint32_t s) {
                            return cgal_direct->distances(std::span<const std::uint32_t>(&s, 1));
                          },
                          0});
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: CGAL direct failed: %s\n", c.name.c_str(), e.what());
    }
    try {
      cgal_idt.emplace(mesh, CgalHeatMethod::Mode::kIntrinsicDelaunay);
      variants.push_back({"CGAL intrinsic Delaunay",
                          [&](std::uint32_t s) {
                            return cgal_idt->distances(std::span<const std::uint32_t>(&s, 1));
                          },
                          0});
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: CGAL iDT failed: %s\n", c.name.c_str(), e.what());
    }
    for (const Variant& var : variants) {
      Acc acc;
      for (std::size_t k = 0; k < sources.size(); ++k) {
        accumulate(acc, var.run(sources[k]), exact[k]);
      }
      double mean = 0;
      for (double r : acc.rel) mean += r;
      mean /= static_cast<double>(std::max<std::size_t>(1, acc.rel.size()));
      const double max_abs =
          acc.abs.empty() ? NAN : *std::max_element(acc.abs.begin(), acc.abs.end());
      std::printf(
          "{\"mesh\":\"%s\",\"vertices\":%zu,\"variant\":\"%s\",\"truth\":\"%s\","
          "\"mean_rel\":%s,\"p99_abs_over_diam\":%s,\"max_abs_over_diam\":%s,"
          "\"nonfinite\":%zu,\"flips\":%zu}\n",
          c.name.c_str(), n, var.name.c_str(), c.analytic ? "analytic" : "exact",
          json(mean).c_str(), json(percentile(acc.abs, 0.99) / acc.diameter).c_str(),
          json(max_abs / acc.diameter).c_str(), acc.nonfinite, var.flips);
      std::fflush(stdout);
    }
  }
  return 0;
}
