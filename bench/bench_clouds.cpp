// bench_clouds: what a point cloud costs to prepare and to hold beside the
// mesh over the same vertices. For each input mesh, its vertices alone are
// the cloud; one JSON object per input on stdout, progress on stderr.
//
//   bench_clouds [options] MESH_FILE...
//     --gen torus:A:B     add a generated torus (A x B vertices)
//     --reps N            prepares of each, median reported (default 3)
//     --large-reps N      the same from --large vertices up (default 1)
//     --large N           (default 500,000)
//     --threads N         PrepareOptions::threads (default 0: every core)
//
// Per input: the mesh's prepare (median) and bytesHeld; the cloud's upload
// report (makeReport, which finds the cloud's components) by itself and
// given the cloud's triangulation, the triangulation alone, the cloud's
// prepare (median) with the phases' times from PrepareStats, and
// bytesHeld; and an upload's work (report and prepare) with the cloud
// triangulated twice (upload_twice_ms) and once (upload_once_ms, the
// prepare given the triangulation, median). The mesh's and the cloud's
// prepares alternate, so a machine shared with other work slows both alike.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "heatgeo/generators.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/io.h"
#include "heatgeo/point_cloud.h"
#include "heatgeo/process_init.h"
#include "heatgeo/report.h"
#include "bench_timing.h"

namespace {

using heatgeo::core::HeatSolver;
using heatgeo::core::Mesh;
using bench_timing::Clock;
using bench_timing::median;
using bench_timing::msSince;

struct Options {
  int reps = 3;
  int large_reps = 1;
  std::size_t large = 500'000;
  unsigned threads = 0;
  std::vector<std::string> inputs;  // files, or "gen:torus:A:B"
};

[[noreturn]] void usage(const std::string& message) {
  std::fprintf(stderr, "bench_clouds: %s\n(see the comment at the top of bench/bench_clouds.cpp)\n",
               message.c_str());
  std::exit(2);
}

Options parseOptions(int argc, char** argv) {
  Options o;
  auto number = [&](int& i) -> long long {
    if (i + 1 >= argc) usage(std::string(argv[i]) + " needs a value");
    const std::string v = argv[++i];
    char* end = nullptr;
    const long long n = std::strtoll(v.c_str(), &end, 10);
    if (end == v.c_str() || *end != '\0' || n < 0) usage("bad number '" + v + "'");
    return n;
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--gen") {
      if (i + 1 >= argc) usage("--gen needs a value");
      o.inputs.push_back("gen:" + std::string(argv[++i]));
    } else if (a == "--reps") {
      o.reps = static_cast<int>(std::max(1LL, number(i)));
    } else if (a == "--large-reps") {
      o.large_reps = static_cast<int>(std::max(1LL, number(i)));
    } else if (a == "--large") {
      o.large = static_cast<std::size_t>(number(i));
    } else if (a == "--threads") {
      o.threads = static_cast<unsigned>(number(i));
    } else if (!a.empty() && a[0] == '-') {
      usage("unknown option " + a);
    } else {
      o.inputs.push_back(a);
    }
  }
  if (o.inputs.empty()) usage("no input");
  return o;
}

std::pair<std::string, Mesh> load(const std::string& input) {
  if (input.rfind("gen:", 0) == 0) {
    int a = 0, b = 0;
    if (std::sscanf(input.c_str(), "gen:torus:%d:%d", &a, &b) != 2 || a < 3 || b < 3) {
      usage("--gen takes torus:A:B");
    }
    return {"torus-" + std::to_string(a) + "x" + std::to_string(b),
            heatgeo::core::torus(a, b, 1.0, 0.3)};
  }
  return {std::filesystem::path(input).filename().string(),
          heatgeo::core::readMeshFile(input).mesh};
}

struct Json {
  std::ostringstream s;
  bool first = true;
  Json& key(const char* k) {
    s << (first ? "{" : ",") << '"' << k << "\":";
    first = false;
    return *this;
  }
  template <class T>
  Json& put(const char* k, const T& v) {
    key(k);
    s << v;
    return *this;
  }
  std::string done() { return s.str() + "}"; }
};

void run(const std::string& input, const Options& o) {
  const auto [name, mesh] = load(input);
  const Mesh cloud{mesh.vertices, {}};
  const std::size_t n = mesh.vertices.size();
  const int reps = n >= o.large ? o.large_reps : o.reps;
  heatgeo::core::PrepareOptions options;
  options.threads = o.threads;
  std::fprintf(stderr, "%s: %zu vertices, %d reps\n", name.c_str(), n, reps);

  // The validation report by itself (it triangulates the cloud on one
  // thread), then as the server's upload makes it: the cloud triangulated
  // once, for the report and then for the preparation.
  auto start = Clock::now();
  const heatgeo::core::MeshReport report = heatgeo::core::makeReport(cloud);
  const double report_ms = msSince(start);
  start = Clock::now();
  const auto tri = heatgeo::core::triangulateCloud(cloud, o.threads);
  const double triangulate_ms = msSince(start);
  start = Clock::now();
  (void)heatgeo::core::makeReport(cloud, {}, tri.get());
  const double report_given_ms = msSince(start);
  heatgeo::core::PrepareOptions given = options;
  given.cloud = tri;
  const std::size_t soup_faces = tri->soup.faces.size();

  std::vector<double> mesh_ms, cloud_ms, given_ms;
  std::size_t mesh_bytes = 0, cloud_bytes = 0;
  heatgeo::core::PrepareStats mesh_stats, cloud_stats;
  for (int r = 0; r < reps; ++r) {
    {
      const auto solver = HeatSolver::prepare(mesh, options);
      mesh_ms.push_back(solver->stats().prepare_ms);
      mesh_bytes = solver->bytesHeld();
      mesh_stats = solver->stats();
    }
    {
      const auto solver = HeatSolver::prepare(cloud, options);
      cloud_ms.push_back(solver->stats().prepare_ms);
      cloud_bytes = solver->bytesHeld();
      cloud_stats = solver->stats();
    }
    given_ms.push_back(HeatSolver::prepare(cloud, given)->stats().prepare_ms);
  }
  const double prepare_given_ms = median(given_ms);
  Json j;
  j.put("mesh", '"' + name + '"').put("vertices", n).put("faces", mesh.faces.size());
  j.put("reps", reps).put("threads", cloud_stats.threads);
  j.put("mesh_prepare_ms", median(mesh_ms)).put("mesh_bytes_held", mesh_bytes);
  j.put("mesh_intrinsic_ms", mesh_stats.intrinsic_ms).put("mesh_factor_ms", mesh_stats.factor_ms);
  j.put("cloud_report_ms", report_ms).put("cloud_components", report.topology.components);
  j.put("cloud_triangulate_ms", triangulate_ms).put("cloud_soup_faces", soup_faces);
  j.put("cloud_prepare_ms", median(cloud_ms)).put("cloud_bytes_held", cloud_bytes);
  j.put("cloud_intrinsic_ms", cloud_stats.intrinsic_ms);
  j.put("cloud_analyze_ms", cloud_stats.analyze_ms).put("cloud_factor_ms", cloud_stats.factor_ms);
  j.put("cloud_locator_ms", cloud_stats.locator_ms).put("cloud_flips", cloud_stats.flips);
  j.put("cloud_merged_faces", cloud_stats.merged_faces);
  j.put("cloud_report_given_ms", report_given_ms).put("cloud_prepare_given_ms", prepare_given_ms);
  j.put("upload_twice_ms", report_ms + median(cloud_ms));
  j.put("upload_once_ms", triangulate_ms + report_given_ms + prepare_given_ms);
  std::printf("%s\n", j.done().c_str());
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  heatgeo::core::initProcessThreading();
  const Options o = parseOptions(argc, argv);
  try {
    for (const std::string& input : o.inputs) run(input, o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_clouds: %s\n", e.what());
    return 1;
  }
  return 0;
}
