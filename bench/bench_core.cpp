// bench_core: heatgeo's prepare and query costs beside CGAL's Heat_method_3
// (Direct mode, the same t = h²) measured in the same run, and the accuracy
// of both against CGAL's exact geodesics where the mesh is small enough.
// One JSON object per mesh on stdout, one line each; progress on stderr.
//
//   bench_core [options] MESH_FILE...
//     --gen icosphere:L | grid:N | irregular:N | torus:A:B   add a generated mesh
//     --method auto|simplicial|supernodal     heatgeo's factorization (PrepareOptions)
//     --ordering auto|amd|metis               heatgeo's fill-reducing ordering
//     --laplacian idt|cotan|refined|auto      heatgeo's Laplacian (default: the engine's, auto)
//     --queries N          single-source queries per method, median reported (default 21)
//     --cgal-queries N     the same for CGAL (default: --queries)
//     --prepare-reps N     prepares per method, median reported (default 1; the
//                          first, cold one is also the one whose memory is
//                          reported; the others alternate heatgeo and CGAL)
//     --batch K,K,...      batched set sizes for distanceBatch (default 16,64)
//     --batch-reps N       repetitions of each batch, median reported (default 3)
//     --no-cgal            skip CGAL's heat method
//     --serial-solve       heatgeo's triangular solves on one thread (PrepareOptions)
//     --double-factors     heatgeo's supernodal factors all in doubles, not compact
//                          (PrepareOptions::compact_factors)
//     --cgal-max-vertices N   skip CGAL's heat method above N vertices (default 2,000,000)
//     --exact-max-vertices N  exact geodesics only up to N vertices (default 50,000:
//                             CGAL's exact method needs about 3 minutes and 16 GB at 104k vertices)
//     --seed N             seed for the random sources (default 1)
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <memory>
#include <numeric>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "exact_geodesics.h"
#include "heatgeo/error.h"
#include "heatgeo/generators.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/io.h"
#include "heatgeo/process_init.h"
#include "bench_timing.h"

namespace {

using heatgeo::cgal_oracle::CgalHeatMethod;
using heatgeo::cgal_oracle::compareDistances;
using heatgeo::cgal_oracle::ExactGeodesics;
using heatgeo::core::HeatSolver;
using heatgeo::core::Mesh;
using heatgeo::core::Source;
using bench_timing::Clock;
using bench_timing::median;
using bench_timing::msSince;

// Resident set size now (not the peak): the growth across a prepare is a
// rough measure of what a method holds, comparable between the two.
long long rssBytes() {
  std::ifstream statm("/proc/self/statm");
  long long pages = 0, resident = 0;
  statm >> pages >> resident;
  return resident * static_cast<long long>(sysconf(_SC_PAGESIZE));
}

long long peakRssBytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<long long>(usage.ru_maxrss) * 1024;
}

struct Options {
  heatgeo::core::PrepareOptions prepare;
  int queries = 21;
  int cgal_queries = -1;
  std::vector<int> batches{16, 64};
  int batch_reps = 3;
  int prepare_reps = 1;
  bool cgal = true;
  std::size_t cgal_max_vertices = 2'000'000;
  std::size_t exact_max_vertices = 50'000;
  unsigned seed = 1;
  std::vector<std::string> files;
  std::vector<std::string> generated;
};

[[noreturn]] void usage(const std::string& message) {
  std::fprintf(stderr, "bench_core: %s\n(see the comment at the top of bench/bench_core.cpp)\n",
               message.c_str());
  std::exit(2);
}

// The value of `flag` among `names`, or a usage error naming both.
template <typename E>
E named(const std::string& flag, const std::string& v,
        std::initializer_list<std::pair<const char*, E>> names) {
  for (const auto& [name, e] : names) {
    if (v == name) return e;
  }
  usage("unknown " + flag + " " + v);
}

Options parseOptions(int argc, char** argv) {
  Options o;
  auto value = [&](int& i) -> std::string {
    if (i + 1 >= argc) usage(std::string(argv[i]) + " needs a value");
    return argv[++i];
  };
  auto number = [&](int& i) -> long long {
    const std::string v = value(i);
    char* end = nullptr;
    const long long n = std::strtoll(v.c_str(), &end, 10);
    if (end == v.c_str() || *end != '\0' || n < 0) usage("bad number '" + v + "'");
    return n;
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--gen") {
      o.generated.push_back(value(i));
    } else if (a == "--method") {
      using heatgeo::core::FactorMethod;
      o.prepare.method = named<FactorMethod>(a, value(i),
                                             {{"auto", FactorMethod::kAuto},
                                              {"simplicial", FactorMethod::kSimplicial},
                                              {"supernodal", FactorMethod::kSupernodal}});
    } else if (a == "--ordering") {
      using heatgeo::core::Ordering;
      o.prepare.ordering = named<Ordering>(
          a, value(i),
          {{"auto", Ordering::kAuto}, {"amd", Ordering::kAmd}, {"metis", Ordering::kMetis}});
    } else if (a == "--laplacian") {
      using heatgeo::core::LaplacianKind;
      o.prepare.laplacian =
          named<LaplacianKind>(a, value(i),
                               {{"idt", LaplacianKind::kIntrinsicDelaunay},
                                {"cotan", LaplacianKind::kCotan},
                                {"refined", LaplacianKind::kIntrinsicDelaunayRefined},
                                {"auto", LaplacianKind::kAuto}});
    } else if (a == "--queries") {
      o.queries = static_cast<int>(number(i));
    } else if (a == "--prepare-reps") {
      o.prepare_reps = std::max(1, static_cast<int>(number(i)));
    } else if (a == "--cgal-queries") {
      o.cgal_queries = static_cast<int>(number(i));
    } else if (a == "--batch") {
      o.batches.clear();
      std::stringstream ss(value(i));
      std::string item;
      while (std::getline(ss, item, ',')) {
        const int k = std::atoi(item.c_str());
        if (k <= 0) usage("bad --batch size '" + item + "'");
        o.batches.push_back(k);
      }
    } else if (a == "--batch-reps") {
      o.batch_reps = std::max(1, static_cast<int>(number(i)));
    } else if (a == "--no-cgal") {
      o.cgal = false;
    } else if (a == "--serial-solve") {
      o.prepare.threads = 1;
    } else if (a == "--double-factors") {
      o.prepare.compact_factors = false;
    } else if (a == "--cgal-max-vertices") {
      o.cgal_max_vertices = static_cast<std::size_t>(number(i));
    } else if (a == "--exact-max-vertices") {
      o.exact_max_vertices = static_cast<std::size_t>(number(i));
    } else if (a == "--seed") {
      o.seed = static_cast<unsigned>(number(i));
    } else if (a == "-h" || a == "--help") {
      usage("usage: bench_core [options] MESH_FILE...");
    } else if (!a.empty() && a[0] == '-') {
      usage("unknown option " + a);
    } else {
      o.files.push_back(a);
    }
  }
  if (o.queries < 1) usage("--queries must be at least 1");
  if (o.cgal_queries < 0) o.cgal_queries = o.queries;
  if (o.files.empty() && o.generated.empty()) usage("no mesh given");
  return o;
}

Mesh generate(const std::string& spec) {
  std::vector<int> args;
  const std::string kind = spec.substr(0, spec.find(':'));
  std::stringstream ss(spec.find(':') == std::string::npos ? "" : spec.substr(spec.find(':') + 1));
  std::string item;
  while (std::getline(ss, item, ':')) args.push_back(std::atoi(item.c_str()));
  auto arg = [&](std::size_t i) {
    if (i >= args.size() || args[i] <= 0) usage("bad --gen " + spec);
    return args[i];
  };
  if (kind == "icosphere") return heatgeo::core::icosphere(arg(0));
  if (kind == "grid") return heatgeo::core::grid(arg(0), arg(0));
  if (kind == "irregular") return heatgeo::core::irregularSquare(arg(0));
  if (kind == "torus") return heatgeo::core::torus(arg(0), arg(1));
  usage("unknown --gen kind " + kind);
}

// JSON output: a tiny writer, numbers with six significant digits,
// non-finite numbers as null.
class Json {
 public:
  void key(const char* k) {
    if (comma_) out_ += ',';
    out_ += '"';
    out_ += k;
    out_ += "\":";
    after_key_ = true;
  }
  void num(double v) {
    prefix();
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    out_ += std::isfinite(v) ? buf : "null";
  }
  void integer(long long v) {
    prefix();
    out_ += std::to_string(v);
  }
  void boolean(bool v) {
    prefix();
    out_ += v ? "true" : "false";
  }
  void str(const std::string& v) {
    prefix();
    out_ += '"';
    for (char c : v) {
      if (static_cast<unsigned char>(c) < 0x20) continue;
      if (c == '"' || c == '\\') out_ += '\\';
      out_ += c;
    }
    out_ += '"';
  }
  void null() {
    prefix();
    out_ += "null";
  }
  void open() {
    prefix();
    out_ += '{';
    comma_ = false;
  }
  void close() {
    out_ += '}';
    comma_ = true;
  }
  const std::string& text() const { return out_; }

 private:
  // Before a value: a comma unless it follows its key or opens an object.
  void prefix() {
    if (!after_key_ && comma_) out_ += ',';
    after_key_ = false;
    comma_ = true;
  }
  std::string out_;
  bool comma_ = false;
  bool after_key_ = false;
};

// heatgeo's prepares, with CGAL's interleaved (see prepareBoth).
struct Prepared {
  std::shared_ptr<const HeatSolver> solver;
  std::vector<double> hg_ms, cg_ms;
  long long hg_rss = 0;
  std::optional<long long> cg_rss;  // growth across CGAL's first prepare
};

// The repetitions alternate with CGAL's, so that both meet the process in
// the same state: a process's first few prepares are slower than later ones
// (fresh memory from the system while malloc's thresholds adapt).
Prepared prepareBoth(const std::string& name, const Mesh& mesh, const Options& o, bool run_cgal) {
  std::fprintf(stderr, "[bench_core] %s: heatgeo prepare (%zu vertices)\n", name.c_str(),
               mesh.numVertices());
  Prepared p;
  const long long rss0 = rssBytes();
  auto start = Clock::now();
  p.solver = HeatSolver::prepare(mesh, o.prepare);
  p.hg_ms.push_back(msSince(start));
  p.hg_rss = rssBytes() - rss0;
  for (int r = 1; r < o.prepare_reps; ++r) {
    start = Clock::now();
    {
      const auto again = HeatSolver::prepare(mesh, o.prepare);
      p.hg_ms.push_back(msSince(start));
    }
    if (run_cgal) {
      const long long rss = rssBytes();
      start = Clock::now();
      {
        const CgalHeatMethod again(mesh, CgalHeatMethod::Mode::kDirect);
        p.cg_ms.push_back(msSince(start));
        if (!p.cg_rss) p.cg_rss = rssBytes() - rss;
      }
    }
  }
  return p;
}

// Single-source queries: a warm-up (its field is kept for the accuracy
// check) and o.queries timed ones.
struct QueryTimes {
  std::vector<double> first;
  std::vector<double> total, heat, field, poisson, continuation;
};

QueryTimes timeQueries(const HeatSolver& solver, const std::vector<std::uint32_t>& sources,
                       int queries) {
  QueryTimes t;
  for (int q = -1; q < queries; ++q) {  // q = -1: warm-up, not counted
    const std::uint32_t s = sources[static_cast<std::size_t>(std::max(q, 0))];
    const std::vector<Source> set{Source::atVertex(s)};
    heatgeo::core::QueryTiming timing;
    const auto start = Clock::now();
    std::vector<double> d = solver.distance(set, &timing);
    const double ms = msSince(start);
    if (q < 0) {
      t.first = std::move(d);
      continue;
    }
    t.total.push_back(ms);
    t.heat.push_back(timing.heat_ms);
    t.field.push_back(timing.field_ms);
    t.poisson.push_back(timing.poisson_ms);
    t.continuation.push_back(timing.continuation_solves);
  }
  return t;
}

void writePrepareStats(Json& j, const Prepared& p, const Options& o) {
  const auto& st = p.solver->stats();
  j.key("prepare_ms");
  j.num(median(p.hg_ms));
  j.key("prepare_reps");
  j.integer(static_cast<long long>(p.hg_ms.size()));
  j.key("analyze_ms");
  j.num(st.analyze_ms);
  j.key("factor_ms");
  j.num(st.factor_ms);
  j.key("compact_factors");
  j.boolean(o.prepare.compact_factors && st.supernodal);
  j.key("laplacian");
  using heatgeo::core::LaplacianKind;
  j.str(st.laplacian == LaplacianKind::kIntrinsicDelaunay          ? "idt"
        : st.laplacian == LaplacianKind::kIntrinsicDelaunayRefined ? "refined"
                                                                   : "cotan");
  j.key("flips");
  j.integer(static_cast<long long>(st.flips));
  j.key("inserted_vertices");
  j.integer(static_cast<long long>(st.inserted_vertices));
  j.key("refine_ms");
  j.num(st.refine_ms);
  j.key("intrinsic_ms");
  j.num(st.intrinsic_ms);
  j.key("supernodal");
  j.boolean(st.supernodal);
  j.key("metis");
  j.boolean(st.metis);
  j.key("time_step");
  j.num(st.time_step);
  j.key("bytes_held");
  j.integer(static_cast<long long>(p.solver->bytesHeld()));
  j.key("rss_growth_bytes");
  j.integer(p.hg_rss);
}

void writeQueryTimes(Json& j, const QueryTimes& t, int queries) {
  j.key("queries");
  j.integer(queries);
  j.key("query_ms");
  j.num(median(t.total));
  j.key("query_heat_ms");
  j.num(median(t.heat));
  j.key("query_field_ms");
  j.num(median(t.field));
  j.key("query_poisson_ms");
  j.num(median(t.poisson));
  j.key("query_continuation_solves");
  j.num(median(t.continuation));
  j.key("query_continuation_solves_mean");
  j.num(std::accumulate(t.continuation.begin(), t.continuation.end(), 0.0) /
        static_cast<double>(t.continuation.size()));
}

// Each batch size of o.batches, random single-vertex sets, the median per
// set over o.batch_reps; returns the largest batch's (the last given).
double timeBatches(Json& j, const std::string& name, const HeatSolver& solver, std::size_t n,
                   std::mt19937& rng, const Options& o) {
  double last_batch_ms = NAN;
  for (int k : o.batches) {
    std::fprintf(stderr, "[bench_core] %s: heatgeo batch of %d\n", name.c_str(), k);
    std::vector<std::vector<Source>> sets;
    std::uniform_int_distribution<std::uint32_t> pick_batch(0, static_cast<std::uint32_t>(n - 1));
    for (int i = 0; i < k; ++i) sets.push_back({Source::atVertex(pick_batch(rng))});
    std::vector<double> reps;
    for (int r = 0; r < o.batch_reps; ++r) {
      const auto start = Clock::now();
      const auto result = solver.distanceBatch(sets);
      reps.push_back(msSince(start) / k);
    }
    const std::string key = "batch" + std::to_string(k) + "_ms_per_set";
    last_batch_ms = median(reps);
    j.key(key.c_str());
    j.num(last_batch_ms);
  }
  return last_batch_ms;
}

// CGAL Heat_method_3, Direct mode: t = h², as heatgeo's default m = 1. Its
// constructor builds both matrices, factors both systems and solves once
// from vertex 0: all of that is its prepare. Returns the warm-up field.
std::vector<double> runCgal(Json& j, const std::string& name, const Mesh& mesh, Prepared& p,
                            const std::vector<std::uint32_t>& sources, double hg_query,
                            double last_batch_ms, const Options& o) {
  std::fprintf(stderr, "[bench_core] %s: CGAL Heat_method_3 prepare\n", name.c_str());
  const long long rss1 = rssBytes();
  auto start = Clock::now();
  CgalHeatMethod cgal(mesh, CgalHeatMethod::Mode::kDirect);
  p.cg_ms.push_back(msSince(start));
  if (!p.cg_rss) p.cg_rss = rssBytes() - rss1;
  const double cg_prepare = median(p.cg_ms);
  std::vector<double> cg_first;
  std::vector<double> cg_times;
  for (int q = -1; q < o.cgal_queries; ++q) {
    const std::uint32_t s = sources[static_cast<std::size_t>(std::max(q, 0))];
    start = Clock::now();
    std::vector<double> d = cgal.distances(std::span(&s, 1));
    const double ms = msSince(start);
    if (q < 0) {
      cg_first = std::move(d);
      continue;
    }
    cg_times.push_back(ms);
  }
  const double cg_query = median(cg_times);
  j.open();
  j.key("prepare_ms");
  j.num(cg_prepare);
  j.key("time_step");
  j.num(cgal.timeStep());
  j.key("rss_growth_bytes");
  j.integer(*p.cg_rss);
  j.key("queries");
  j.integer(o.cgal_queries);
  j.key("query_ms");
  j.num(cg_query);
  j.close();
  j.key("ratio_prepare_cgal_over_heatgeo");
  j.num(cg_prepare / median(p.hg_ms));
  j.key("ratio_query_cgal_over_heatgeo");
  j.num(cg_query / hg_query);
  if (std::isfinite(last_batch_ms)) {
    // CGAL has no batched solve: its per-set cost is its per-query cost.
    j.key("ratio_query_cgal_over_heatgeo_batched");
    j.num(cg_query / last_batch_ms);
  }
  return cg_first;
}

// Accuracy against exact geodesics from one source (the warm-up one).
void writeAccuracy(Json& j, const std::string& name, const Mesh& mesh, std::uint32_t source,
                   const std::vector<double>& hg_first, const std::vector<double>& cg_first) {
  std::fprintf(stderr, "[bench_core] %s: exact geodesics\n", name.c_str());
  const auto start = Clock::now();
  ExactGeodesics exact(mesh);
  const std::vector<double> e = exact.distances(std::vector<Source>{Source::atVertex(source)});
  const double exact_ms = msSince(start);
  j.open();
  j.key("source");
  j.integer(source);
  j.key("exact_ms");
  j.num(exact_ms);
  j.key("heatgeo_mean_relative_error");
  j.num(compareDistances(hg_first, e).mean_relative);
  j.key("cgal_mean_relative_error");
  if (cg_first.empty()) {
    j.null();
  } else {
    j.num(compareDistances(cg_first, e).mean_relative);
  }
  j.close();
}

void benchMesh(const std::string& name, const Mesh& mesh, double load_ms, const Options& o) {
  const std::size_t n = mesh.numVertices();
  std::mt19937 rng(o.seed);
  std::uniform_int_distribution<std::uint32_t> pick(0, static_cast<std::uint32_t>(n - 1));
  std::vector<std::uint32_t> sources(static_cast<std::size_t>(std::max(o.queries, o.cgal_queries)));
  for (auto& s : sources) s = pick(rng);

  Json j;
  j.open();
  j.key("mesh");
  j.str(name);
  j.key("vertices");
  j.integer(static_cast<long long>(n));
  j.key("faces");
  j.integer(static_cast<long long>(mesh.numFaces()));
  j.key("load_ms");
  j.num(load_ms);

  const bool run_cgal = o.cgal && n <= o.cgal_max_vertices;
  Prepared prepared = prepareBoth(name, mesh, o, run_cgal);
  const QueryTimes queries = timeQueries(*prepared.solver, sources, o.queries);
  j.key("heatgeo");
  j.open();
  writePrepareStats(j, prepared, o);
  writeQueryTimes(j, queries, o.queries);
  const double last_batch_ms = timeBatches(j, name, *prepared.solver, n, rng, o);
  j.close();

  std::vector<double> cg_first;
  j.key("cgal");
  if (!run_cgal) {
    j.null();
    j.key("cgal_skipped");
    j.str(o.cgal ? "more than --cgal-max-vertices" : "--no-cgal");
  } else {
    cg_first = runCgal(j, name, mesh, prepared, sources, median(queries.total), last_batch_ms, o);
  }

  j.key("accuracy");
  if (n > o.exact_max_vertices) {
    j.null();
    j.key("accuracy_skipped");
    j.str("more than --exact-max-vertices");
  } else {
    writeAccuracy(j, name, mesh, sources[0], queries.first, cg_first);
  }
  j.key("peak_rss_bytes");
  j.integer(peakRssBytes());
  j.close();
  std::printf("%s\n", j.text().c_str());
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  heatgeo::core::initProcessThreading();
  const Options o = parseOptions(argc, argv);
  int failures = 0;
  auto run = [&](const std::string& name, auto&& load) {
    try {
      const auto start = Clock::now();
      const Mesh mesh = load();
      benchMesh(name, mesh, msSince(start), o);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "[bench_core] %s: %s\n", name.c_str(), e.what());
      ++failures;
    }
  };
  for (const std::string& file : o.files) {
    run(std::filesystem::path(file).filename().string(),
        [&] { return heatgeo::core::readMeshFile(file).mesh; });
  }
  for (const std::string& spec : o.generated) {
    run(spec, [&] { return generate(spec); });
  }
  return failures == 0 ? 0 : 1;
}
