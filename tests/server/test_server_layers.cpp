// Unit tests of the server's lower layers and of the one error mapping:
// domain faults to statuses and codes, the single-flight component, the
// queries' thread budget, a full disk (507, nothing left behind) and a
// stored mesh that fails its checksum.
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <future>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <vector>

#include "heatgeo/generators.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/io.h"
#include "heatgeo/server/api_error.h"
#include "heatgeo/server/domain_error.h"
#include "heatgeo/server/fairness.h"
#include "heatgeo/server/service.h"
#include "heatgeo/server/single_flight.h"

namespace heatgeo::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace std::chrono_literals;

struct TempDir {
  fs::path path;
  TempDir() {
    char tmpl[] = "/tmp/heatgeo-layers-XXXXXX";
    path = ::mkdtemp(tmpl);
  }
  ~TempDir() { fs::remove_all(path); }
};

// Polls `done` until it holds or 30 s pass (a deadline, not a sleep).
template <class Pred>
bool waitFor(Pred done) {
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::yield();
  }
  return true;
}

std::size_t filesIn(const fs::path& dir) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

HttpRequest request(std::string method, std::string path, std::string body = {}) {
  HttpRequest req;
  req.method = std::move(method);
  req.path = std::move(path);
  req.request_id = "test";
  req.body = std::move(body);
  return req;
}

// The table as proto/openapi.yaml documents it.
TEST(ErrorMapping, EveryFaultHasItsStatusAndCode) {
  struct Row {
    Fault fault;
    int status;
    const char* code;
    const char* retry_after;  // nullptr: no header
  };
  const Row rows[] = {
      {Fault::kNotFound, 404, "not_found", nullptr},
      {Fault::kBusy, 503, "overloaded", "1"},
      {Fault::kShuttingDown, 503, "unavailable", "1"},
      {Fault::kTooLarge, 413, "too_large", nullptr},
      {Fault::kQuotaExceeded, 413, "quota_exceeded", nullptr},
      {Fault::kConcurrencyLimit, 429, "concurrency_limit", "1"},
      {Fault::kRateLimited, 429, "rate_limited", "1"},
      {Fault::kStoredMeshCorrupt, 500, "stored_mesh_corrupt", nullptr},
      {Fault::kOutOfSpace, 507, "insufficient_storage", nullptr},
      {Fault::kMeshPreparing, 503, "mesh_preparing", "1"},
      {Fault::kExactTimeout, 504, "exact_timeout", nullptr},
      {Fault::kDeadlineExceeded, 504, "deadline_exceeded", nullptr},
  };
  for (const auto& row : rows) {
    const auto mapped =
        toApiError(std::make_exception_ptr(DomainError(row.fault, "detail /var/lib/x")));
    EXPECT_EQ(mapped.error.status(), row.status) << row.code;
    EXPECT_EQ(mapped.error.code(), row.code);
    EXPECT_EQ(faultName(row.fault), row.code);
    const HttpResponse res = errorResponse(mapped.error);
    EXPECT_EQ(res.header("Retry-After"),
              row.retry_after ? std::optional<std::string>(row.retry_after) : std::nullopt)
        << row.code;
    const std::string message = json::parse(res.body)["error"]["message"];
    if (row.status >= 500 && row.status != 503) {
      // A 5xx never sends the internal text (it names files); it is logged.
      EXPECT_EQ(message.find("/var/lib/x"), std::string::npos) << row.code;
      EXPECT_EQ(mapped.internal_detail, "detail /var/lib/x");
    } else {
      EXPECT_EQ(message, "detail /var/lib/x") << row.code;
      EXPECT_TRUE(mapped.internal_detail.empty());
    }
  }
  // A rate limit carries its own wait, rounded up to whole seconds.
  const auto limited =
      toApiError(std::make_exception_ptr(DomainError(Fault::kRateLimited, "slow down", 2.2)));
  EXPECT_EQ(limited.error.retryAfter(), 3);
}

// Every code the mapping can produce is one the contract lists.
TEST(ErrorMapping, EveryFaultCodeIsInTheErrorSchema) {
  std::ifstream in(std::string(HEATGEO_SOURCE_DIR) + "/proto/schemas/error.json");
  ASSERT_TRUE(in);
  const json schema = json::parse(in);
  const auto codes =
      schema["properties"]["error"]["properties"]["code"]["enum"].get<std::vector<std::string>>();
  for (Fault f : {Fault::kNotFound, Fault::kBusy, Fault::kShuttingDown, Fault::kTooLarge,
                  Fault::kQuotaExceeded, Fault::kConcurrencyLimit, Fault::kRateLimited,
                  Fault::kStoredMeshCorrupt, Fault::kOutOfSpace, Fault::kMeshPreparing,
                  Fault::kExactTimeout, Fault::kDeadlineExceeded}) {
    EXPECT_NE(std::find(codes.begin(), codes.end(), std::string(faultName(f))), codes.end())
        << faultName(f);
  }
}

TEST(SingleFlight, ConcurrentCallersShareOneRun) {
  SingleFlight<std::string, int> flight;
  const auto far = std::chrono::steady_clock::now() + 30s;
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  std::atomic<int> runs{0};
  auto work = [&] {
    ++runs;
    released.wait();
    return 42;
  };
  std::vector<std::future<SingleFlight<std::string, int>::Result>> results;
  results.push_back(std::async(std::launch::async, [&] { return *flight.run("k", work, far); }));
  ASSERT_TRUE(waitFor([&] { return flight.inFlight("k"); }));
  for (int i = 0; i < 5; ++i) {
    results.push_back(std::async(std::launch::async, [&] { return *flight.run("k", work, far); }));
  }
  ASSERT_TRUE(waitFor([&] { return flight.waiters("k") == 5; }));
  // A waiter whose deadline passes gives up without cancelling the run.
  EXPECT_FALSE(flight.run("k", work, std::chrono::steady_clock::now() + 1ms));
  release.set_value();
  int ran = 0;
  for (auto& r : results) {
    const auto got = r.get();
    EXPECT_EQ(got.value, 42);
    ran += got.ran;
  }
  EXPECT_EQ(runs.load(), 1);
  EXPECT_EQ(ran, 1);
  EXPECT_FALSE(flight.inFlight("k"));
  // An exception reaches the caller, and the next call runs again.
  EXPECT_THROW(flight.run(
                   "k", []() -> int { throw std::runtime_error("x"); }, far),
               std::runtime_error);
  EXPECT_EQ(flight
                .run(
                    "k", [] { return 7; }, far)
                ->value,
            7);
}

TEST(ThreadBudget, GrantsWhatIsFreeUpToTheMaximum) {
  ThreadBudget budget(3, 10);
  const auto far = ThreadBudget::Clock::now() + 30s;
  EXPECT_EQ(budget.acquire("a", 2, far), 2u);
  EXPECT_EQ(budget.acquire("b", 2, far), 1u);  // one unit was free
  EXPECT_EQ(budget.inUse(), 3u);
  auto c = std::async(std::launch::async, [&] { return budget.acquire("c", 5, far); });
  ASSERT_TRUE(waitFor([&] { return budget.waiting() == 1; }));
  budget.release(2);
  EXPECT_EQ(c.get(), 2u);  // both freed units, not more than are free
  EXPECT_EQ(budget.inUse(), 3u);
  budget.release(1);
  budget.release(2);
  EXPECT_EQ(budget.inUse(), 0u);
  EXPECT_EQ(budget.acquire("d", 0, far), 1u);  // at least one
  budget.release(1);
}

TEST(ThreadBudget, ConcurrentQueriesNeverExceedTheBudget) {
  constexpr std::size_t kUnits = 3;
  ThreadBudget budget(kUnits, 100);
  std::atomic<std::size_t> in_use{0};
  std::atomic<std::size_t> peak{0};
  std::atomic<bool> over{false};
  std::vector<std::thread> threads;
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&, t] {
      const std::string client = "client" + std::to_string(t % 3);
      for (int i = 0; i < 300; ++i) {
        const std::size_t got =
            budget.acquire(client, 1 + (t + i) % 3, ThreadBudget::Clock::now() + 30s);
        if (got == 0 || got > kUnits) over = true;
        const std::size_t now = in_use += got;
        if (now > kUnits) over = true;
        std::size_t p = peak.load();
        while (now > p && !peak.compare_exchange_weak(p, now)) {
        }
        in_use -= got;
        budget.release(got);
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_FALSE(over.load());
  EXPECT_LE(peak.load(), kUnits);
  EXPECT_GE(peak.load(), 1u);
  EXPECT_EQ(budget.inUse(), 0u);
  EXPECT_EQ(budget.waiting(), 0u);
}

// Queries through the service: whatever the concurrency, the units in use
// never exceed --solve-threads, and every answer is the core's.
TEST(ThreadBudget, ConcurrentServiceQueriesStayWithinTheSolveThreads) {
  TempDir dir;
  Config config;
  config.data_dir = dir.path.string();
  config.solve_threads = 2;
  config.query_threads = 2;
  Service service(config);
  const core::Mesh mesh = core::icosphere(3);
  const std::string body = core::writeMesh(mesh, core::MeshFormat::kRaw);
  UploadRequest up;
  up.body = body;
  const std::string id = json::parse(service.uploads().handle(up).body)["id"];
  const auto reference = core::HeatSolver::prepare(mesh);

  std::atomic<bool> done{false};
  std::atomic<std::size_t> peak{0};
  std::thread monitor([&] {
    while (!done) {
      peak = std::max(peak.load(), service.queryThreads().inUse());
      std::this_thread::yield();
    }
  });
  std::vector<std::thread> clients;
  std::atomic<int> mismatches{0};
  for (int t = 0; t < 6; ++t) {
    clients.emplace_back([&, t] {
      for (int i = 0; i < 4; ++i) {
        DistanceRequest q;
        q.mesh_id = id;
        const auto v = static_cast<std::uint32_t>(7 * t + i);
        q.sets.push_back({core::Source::atVertex(v)});
        if (t % 2 == 1) {
          q.sets.push_back({core::Source::atVertex(v + 1)});
          q.batched = true;
        }
        const HttpResponse res = service.queries().handle(q, Clock::now());
        if (res.status != 200) {
          ++mismatches;
          continue;
        }
        const json j = json::parse(res.body);
        for (std::size_t k = 0; k < q.sets.size(); ++k) {
          const auto got =
              (q.batched ? j["fields"][k]["distances"] : j["distances"]).get<std::vector<double>>();
          const auto want = reference->distance(q.sets[k]);
          for (std::size_t n = 0; n < want.size(); ++n) {
            if (std::abs(got[n] - want[n]) > 1e-9) {
              ++mismatches;
              break;
            }
          }
        }
      }
    });
  }
  for (auto& c : clients) c.join();
  done = true;
  monitor.join();
  EXPECT_EQ(mismatches.load(), 0);
  EXPECT_LE(peak.load(), 2u);
  EXPECT_EQ(service.queryThreads().inUse(), 0u);
}

// Writes fail with ENOSPC from the `fail_from`-th write on.
FileOps fullDiskAfter(int fail_from, std::shared_ptr<std::atomic<int>> writes) {
  FileOps ops = FileOps::system();
  auto real = ops.write;
  ops.write = [=](int fd, const void* data, std::size_t size) -> ssize_t {
    if ((*writes)++ >= fail_from) {
      errno = ENOSPC;
      return -1;
    }
    return real(fd, data, size);
  };
  return ops;
}

TEST(DiskFull, UploadAnswers507AndLeavesNothingBehind) {
  const std::string body = core::writeMesh(core::icosphere(1), core::MeshFormat::kOff);
  // 0: the .mesh fails; 1: the .mesh is written and its .json fails; 2: the
  // blob is committed and the owner's reference fails.
  for (int fail_from : {0, 1, 2}) {
    SCOPED_TRACE(fail_from);
    TempDir dir;
    Config config;
    config.data_dir = dir.path.string();
    auto writes = std::make_shared<std::atomic<int>>(0);
    {
      Service service(config, fullDiskAfter(fail_from, writes));
      HttpRequest up = request("POST", "/v1/meshes", body);
      const HttpResponse res = service.handle(up, Clock::now());
      EXPECT_EQ(res.status, 507);
      EXPECT_EQ(json::parse(res.body)["error"]["code"], "insufficient_storage");
      EXPECT_GT(writes->load(), fail_from);
      EXPECT_EQ(filesIn(dir.path / "meshes"), 0u);
      EXPECT_EQ(filesIn(dir.path / "tmp"), 0u);
      EXPECT_TRUE(service.registry().list().empty());
      HttpRequest list = request("GET", "/v1/meshes");
      const HttpResponse listed = service.handle(list, Clock::now());
      EXPECT_EQ(json::parse(listed.body)["count"], 0);
    }
    // With space again, the same upload is stored as new.
    Service service(config);
    HttpRequest up = request("POST", "/v1/meshes", body);
    EXPECT_EQ(service.handle(up, Clock::now()).status, 201);
  }
}

TEST(StoredMeshCorrupt, QueriesPreparesAndGeometryReportItAndTheLogNamesTheFile) {
  TempDir dir;
  Config config;
  config.data_dir = dir.path.string();
  std::string id;
  {
    Service service(config);
    HttpRequest up =
        request("POST", "/v1/meshes", core::writeMesh(core::icosphere(1), core::MeshFormat::kOff));
    const HttpResponse res = service.handle(up, Clock::now());
    ASSERT_EQ(res.status, 201);
    id = json::parse(res.body)["id"];
  }
  // Auth off: the API ID is the content ID, the name of the stored file.
  const fs::path file = dir.path / "meshes" / (id + ".mesh");
  ASSERT_TRUE(fs::exists(file));
  {
    std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(fs::file_size(file) - 3));
    char byte = 0;
    f.read(&byte, 1);
    f.seekp(static_cast<std::streamoff>(fs::file_size(file) - 3));
    byte = static_cast<char>(byte ^ 0x5a);
    f.write(&byte, 1);
  }
  std::ostringstream log;
  auto previous = spdlog::default_logger();
  spdlog::set_default_logger(std::make_shared<spdlog::logger>(
      "capture", std::make_shared<spdlog::sinks::ostream_sink_mt>(log)));
  {
    Service service(config);  // a fresh cache: the solver must come from disk
    for (auto [method, path, body] :
         {std::tuple<const char*, std::string, std::string>{
              "POST", "/v1/meshes/" + id + "/distance", R"({"sources": [0]})"},
          {"POST", "/v1/meshes/" + id + "/prepare", ""},
          {"GET", "/v1/meshes/" + id + "/geometry", ""}}) {
      HttpRequest req = request(method, path, body);
      const HttpResponse res = service.handle(req, Clock::now());
      EXPECT_EQ(res.status, 500) << path;
      EXPECT_EQ(json::parse(res.body)["error"]["code"], "stored_mesh_corrupt") << path;
      EXPECT_EQ(res.body.find(dir.path.string()), std::string::npos);
    }
  }
  spdlog::set_default_logger(previous);
  const std::string text = log.str();
  std::size_t checksum_lines = 0;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    if (line.find("fails its checksum") != std::string::npos &&
        line.find("file=" + file.string()) != std::string::npos) {
      ++checksum_lines;
    }
  }
  // One line per failed read of the file (three requests).
  EXPECT_EQ(checksum_lines, 3u) << text;
}

// A path request whose deadline has passed by the time its tracing starts
// (received two timeouts ago: the mesh is cached and the threads are free,
// so it gets that far) stops before its first target with 504
// deadline_exceeded; the same request on time gets its paths.
TEST(PathDeadline, TracingPastTheDeadlineAnswers504) {
  TempDir dir;
  Config config;
  config.data_dir = dir.path.string();
  Service service(config);
  const std::string mesh = core::writeMesh(core::icosphere(4), core::MeshFormat::kRaw);
  UploadRequest up;
  up.body = mesh;
  const std::string id = json::parse(service.uploads().handle(up).body)["id"];
  json body = {{"source", 0}, {"targets", json::array()}};
  for (std::size_t v = 1; v <= config.limits.max_path_targets; ++v) {  // the most allowed
    body["targets"].push_back(20 * v);
  }
  HttpRequest late = request("POST", "/v1/meshes/" + id + "/path", body.dump());
  const auto timeout = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(config.limits.request_timeout_s));
  const HttpResponse res = service.handle(late, Clock::now() - 2 * timeout);
  EXPECT_EQ(res.status, 504) << res.body;
  EXPECT_EQ(json::parse(res.body)["error"]["code"], "deadline_exceeded");
  EXPECT_EQ(service.queryThreads().inUse(), 0u);
  HttpRequest on_time = request("POST", "/v1/meshes/" + id + "/path", body.dump());
  const HttpResponse ok = service.handle(on_time, Clock::now());
  ASSERT_EQ(ok.status, 200) << ok.body;
  EXPECT_EQ(json::parse(ok.body)["paths"].size(), body["targets"].size());
}

}  // namespace
}  // namespace heatgeo::server
