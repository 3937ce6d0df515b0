// Unit tests of heatgeo_server_lib without sockets: encoders, IDs, request
// parsing, the cache (LRU order, single flight), storage and the handlers on
// plain request structs.
#include <gtest/gtest.h>
#include <zlib.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <thread>

#include "heatgeo/generators.h"
#include "heatgeo/geodesic_path.h"
#include "heatgeo/io.h"
#include "heatgeo/server/api_error.h"
#include "heatgeo/server/codec.h"
#include "heatgeo/server/json_out.h"
#include "heatgeo/server/mesh_id.h"
#include "heatgeo/server/requests.h"
#include "heatgeo/server/service.h"
#include "heatgeo/server/solver_cache.h"
#include "heatgeo/server/storage.h"
#include "wait_until.h"

namespace heatgeo::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
constexpr double kInf = std::numeric_limits<double>::infinity();

struct TempDir {
  fs::path path;
  TempDir() {
    char tmpl[] = "/tmp/heatgeo-unit-XXXXXX";
    path = ::mkdtemp(tmpl);
  }
  ~TempDir() { fs::remove_all(path); }
};

TEST(JsonOut, ShortestRoundTripAndNullForNonFinite) {
  std::string s;
  const std::vector<double> v{0.0,       0.1,  1.0 / 3, 1e-300,
                              12345.678, kInf, -kInf,   std::numeric_limits<double>::quiet_NaN()};
  appendNumberArray(s, v);
  const json j = json::parse(s);
  ASSERT_EQ(j.size(), v.size());
  for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(j[i].get<double>(), v[i]);
  for (std::size_t i = 5; i < v.size(); ++i) EXPECT_TRUE(j[i].is_null());
  EXPECT_EQ(maxFinite(v), 12345.678);
  EXPECT_TRUE(std::isnan(maxFinite(std::vector<double>{kInf})));
  std::string str;
  appendString(str, "a\"b\\c\n");
  EXPECT_EQ(json::parse(str).get<std::string>(), "a\"b\\c\n");
}

TEST(Codec, GzipRoundTripAndAcceptEncoding) {
  const std::string data(100000, 'x');
  const std::string gz = gzipCompress(data);
  EXPECT_LT(gz.size(), data.size() / 10);
  std::string out(data.size(), '\0');
  z_stream zs{};
  inflateInit2(&zs, 31);
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(gz.data()));
  zs.avail_in = static_cast<uInt>(gz.size());
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = static_cast<uInt>(out.size());
  EXPECT_EQ(inflate(&zs, Z_FINISH), Z_STREAM_END);
  inflateEnd(&zs);
  EXPECT_EQ(out, data);
  EXPECT_TRUE(acceptsGzip("gzip"));
  EXPECT_TRUE(acceptsGzip("deflate, gzip;q=0.5"));
  EXPECT_TRUE(acceptsGzip("*"));
  EXPECT_FALSE(acceptsGzip("gzip;q=0"));
  EXPECT_FALSE(acceptsGzip("br, deflate"));
  EXPECT_FALSE(acceptsGzip(""));
  std::string f;
  appendFloat32Le(f, std::vector<double>{1.0, kInf});
  ASSERT_EQ(f.size(), 8u);
  EXPECT_EQ(f.substr(0, 4), std::string("\x00\x00\x80\x3f", 4));
  EXPECT_EQ(f.substr(4, 4), std::string("\x00\x00\x80\x7f", 4));
}

TEST(MeshId, CanonicalFormDecidesTheId) {
  const core::Mesh m = core::icosphere(1);
  const std::string bytes = canonicalMeshBytes(m);
  const core::Mesh back = meshFromCanonicalBytes(bytes);
  EXPECT_EQ(back.vertices, m.vertices);
  EXPECT_EQ(back.faces, m.faces);
  const std::string id = meshId(bytes, {});
  EXPECT_TRUE(isValidMeshId(id));
  EXPECT_EQ(id, meshId(canonicalMeshBytes(back), {}));
  MeshOptions other;
  other.time_factor = 2;
  EXPECT_NE(id, meshId(bytes, other));
  other = {};
  other.boundary = core::BoundaryCondition::kDirichlet;
  EXPECT_NE(id, meshId(bytes, other));
  core::Mesh negzero = m;
  negzero.vertices[0][0] = 0.0;
  core::Mesh poszero = negzero;
  negzero.vertices[0][0] = -0.0;
  EXPECT_EQ(canonicalMeshBytes(negzero), canonicalMeshBytes(poszero));
  EXPECT_THROW(meshFromCanonicalBytes(bytes.substr(0, bytes.size() - 1)), core::Error);
  EXPECT_FALSE(isValidMeshId("ABC"));
  EXPECT_FALSE(isValidMeshId(std::string(64, 'g')));
}

int statusOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ApiError& e) {
    return e.status();
  }
  return 0;
}

TEST(Requests, DistanceParsing) {
  Limits limits;
  limits.max_sources = 3;
  limits.max_batch = 2;
  HttpRequest req;
  req.path_params["id"] = "abc";
  req.body = R"({"sources": [1, {"face": 2, "bary": [1, 0, 0]}], "targets": [4]})";
  req.headers["accept"] = "application/octet-stream";
  const auto d = parseDistanceRequest(req, limits);
  EXPECT_EQ(d.mesh_id, "abc");
  ASSERT_EQ(d.sets.size(), 1u);
  EXPECT_EQ(d.sets[0][0].vertex, 1u);
  EXPECT_EQ(d.sets[0][1].kind, core::Source::Kind::kPoint);
  EXPECT_EQ(d.sets[0][1].point.face, 2u);
  EXPECT_TRUE(d.has_targets);
  EXPECT_TRUE(d.binary);
  EXPECT_FALSE(d.batched);

  auto status = [&](const std::string& body) {
    HttpRequest r;
    r.body = body;
    return statusOf([&] { parseDistanceRequest(r, limits); });
  };
  EXPECT_EQ(status("{"), 400);
  EXPECT_EQ(status(R"({"sources": [0, 1, 2, 3]})"), 413);
  EXPECT_EQ(status(R"({"source_sets": [[0], [1], [2]]})"), 413);
  EXPECT_EQ(status(R"({"sources": [-4]})"), 422);
  EXPECT_EQ(status(R"({"sources": [0.5]})"), 400);
  EXPECT_EQ(status(R"({"sources": [{"face": 1, "bary": [0, 0, 0]}]})"), 400);
  EXPECT_EQ(status(R"({"source_sets": [[0], [1]]})"), 0);
}

TEST(Requests, UploadFormatAndOptions) {
  HttpRequest req;
  req.body = "OFF";
  req.headers["content-type"] = "model/x-obj; charset=utf-8";
  EXPECT_EQ(parseUploadRequest(req).format, core::MeshFormat::kObj);
  req.headers["content-type"] = "application/sla";
  EXPECT_EQ(parseUploadRequest(req).format, core::MeshFormat::kStl);
  req.headers["content-type"] = "application/octet-stream";
  EXPECT_EQ(parseUploadRequest(req).format, core::MeshFormat::kAuto);
  req.query.emplace("format", "ply");
  EXPECT_EQ(parseUploadRequest(req).format, core::MeshFormat::kPly);
  req.query.emplace("time_factor", "0.5");
  req.query.emplace("boundary", "dirichlet");
  EXPECT_EQ(parseUploadRequest(req).options.laplacian, core::LaplacianKind::kAuto);
  req.query.emplace("laplacian", "cotan");
  const auto u = parseUploadRequest(req);
  EXPECT_EQ(u.options.time_factor, 0.5);
  EXPECT_EQ(u.options.boundary, core::BoundaryCondition::kDirichlet);
  EXPECT_EQ(u.options.laplacian, core::LaplacianKind::kCotan);
  req.query.erase("laplacian");
  req.query.emplace("laplacian", "intrinsic_delaunay_refined");
  EXPECT_EQ(parseUploadRequest(req).options.laplacian,
            core::LaplacianKind::kIntrinsicDelaunayRefined);
  req.headers["content-type"] = "image/png";
  req.query.clear();
  EXPECT_EQ(statusOf([&] { parseUploadRequest(req); }), 415);
  req.headers.clear();
  req.query.emplace("time_factor", "0");
  EXPECT_EQ(statusOf([&] { parseUploadRequest(req); }), 400);
}

TEST(ErrorMapping, CoreCodesToStatuses) {
  using core::ErrorCode;
  EXPECT_EQ(httpStatus(ErrorCode::kInvalidInput), 400);
  EXPECT_EQ(httpStatus(ErrorCode::kInvalidMesh), 422);
  EXPECT_EQ(httpStatus(ErrorCode::kOutOfRange), 422);
  EXPECT_EQ(httpStatus(ErrorCode::kTooLarge), 413);
  EXPECT_EQ(httpStatus(ErrorCode::kUnsupportedFormat), 415);
  EXPECT_EQ(httpStatus(ErrorCode::kInternal), 500);
  // 5xx never carries the internal text.
  auto mapped = toApiError(std::make_exception_ptr(std::runtime_error("secret /etc/path")));
  EXPECT_EQ(mapped.error.status(), 500);
  EXPECT_EQ(std::string(mapped.error.what()).find("secret"), std::string::npos);
  EXPECT_EQ(mapped.internal_detail, "secret /etc/path");
  mapped =
      toApiError(std::make_exception_ptr(core::Error(core::ErrorCode::kIo, "disk /var/x failed")));
  EXPECT_EQ(mapped.error.status(), 500);
  EXPECT_EQ(std::string(mapped.error.what()).find("/var/x"), std::string::npos);
  mapped =
      toApiError(std::make_exception_ptr(core::Error(core::ErrorCode::kInvalidMesh, "face 3")));
  EXPECT_EQ(mapped.error.status(), 422);
  EXPECT_EQ(mapped.error.code(), "invalid_mesh");
  EXPECT_STREQ(mapped.error.what(), "face 3");
}

TEST(SolverCache, LruEvictionAndSingleFlight) {
  const auto a = core::HeatSolver::prepare(core::grid(6, 6));
  const auto b = core::HeatSolver::prepare(core::grid(6, 7));
  const auto c = core::HeatSolver::prepare(core::grid(7, 7));
  const std::uint64_t budget = a->bytesHeld() + b->bytesHeld() + c->bytesHeld() / 2;
  SolverCache cache(budget, nullptr);
  const auto deadline = Clock::now() + std::chrono::seconds(10);
  cache.insert("a", a);
  cache.insert("b", b);
  // Touch a so that b is the least recently used.
  EXPECT_TRUE(cache
                  .get(
                      "a", [] { return SolverPtr(); }, deadline)
                  .hit);
  cache.insert("c", c);
  EXPECT_EQ(cache.state("b"), SolverCache::State::kAbsent);
  EXPECT_EQ(cache.state("a"), SolverCache::State::kCached);
  EXPECT_EQ(cache.state("c"), SolverCache::State::kCached);
  EXPECT_LE(cache.bytesHeld(), budget);

  // Single flight: the first get's load is held until seven more gets for
  // the same ID have been issued while it is in flight.
  std::atomic<int> loads{0};
  std::vector<std::thread> threads;
  std::atomic<int> loaded_here{0};
  std::atomic<int> issued{0};
  std::atomic<bool> release{false};
  auto getB = [&] {
    auto r = cache.get(
        "b",
        [&] {
          ++loads;
          EXPECT_TRUE(test::waitUntil([&] { return release.load(); })) << "load never released";
          return b;
        },
        deadline);
    EXPECT_EQ(r.solver, b);
    loaded_here += r.loaded;
  };
  threads.emplace_back(getB);
  ASSERT_TRUE(test::waitUntil([&] { return cache.state("b") == SolverCache::State::kLoading; }))
      << "the first get never started loading";
  for (int i = 1; i < 8; ++i) {
    threads.emplace_back([&] {
      ++issued;
      getB();
    });
  }
  ASSERT_TRUE(test::waitUntil([&] { return issued.load() == 7; })) << "the other gets never ran";
  release = true;
  for (auto& t : threads) t.join();
  EXPECT_EQ(loads.load(), 1);
  EXPECT_EQ(loaded_here.load(), 1);

  // A failed load reaches every waiter and is retried next time.
  EXPECT_THROW(cache.get(
                   "z", []() -> SolverPtr { throw std::runtime_error("x"); }, deadline),
               std::runtime_error);
  EXPECT_EQ(cache.state("z"), SolverCache::State::kAbsent);
}

// A solver's bytes grow when its path tracer is built; recount charges the
// growth and evicts the least recently used others past the budget.
TEST(SolverCache, RecountChargesTheTracerAndEvicts) {
  const auto a = core::HeatSolver::prepare(core::grid(8, 8));
  const auto b = core::HeatSolver::prepare(core::grid(6, 7));
  const std::size_t a0 = a->bytesHeld();
  const std::size_t tracer = core::PathTracer(a->mesh()).bytesHeld();
  SolverCache cache(a0 + b->bytesHeld() + tracer / 2, nullptr);
  cache.insert("b", b);
  cache.insert("a", a);  // most recently used
  a->pathTracer();
  EXPECT_EQ(cache.bytesOf("a"), a0);  // charged at insertion only
  cache.recount("a");
  EXPECT_EQ(cache.bytesOf("a"), a0 + tracer);
  EXPECT_EQ(cache.state("b"), SolverCache::State::kAbsent);
  EXPECT_EQ(cache.bytesHeld(), a0 + tracer);
  cache.recount("gone");  // not cached: nothing to do
}

TEST(Storage, CommitMarkerAndRemoval) {
  TempDir dir;
  MeshStore store(dir.path);
  const core::Mesh m = core::grid(2, 2);
  const std::string bytes = canonicalMeshBytes(m);
  StoredMeta meta;
  meta.id = meshId(bytes, {});
  meta.report = json{{"format", "off"}};
  meta.mesh_bytes = bytes.size();
  meta.vertices = m.numVertices();
  meta.faces = m.numFaces();
  meta.created_at = utcNow();
  EXPECT_FALSE(store.isCommitted(meta.id));
  EXPECT_TRUE(store.put(meta, bytes));
  EXPECT_TRUE(store.isCommitted(meta.id));
  // A second writer of the same ID (another replica) is told it did not
  // create it, and the first writer's metadata stays.
  StoredMeta later = meta;
  later.created_at = "2000-01-01T00:00:00Z";
  EXPECT_FALSE(MeshStore(dir.path).put(later, bytes));
  EXPECT_EQ(store.getMeta(meta.id)->created_at, meta.created_at);
  auto listed = store.list();
  ASSERT_EQ(listed.size(), 1u);
  EXPECT_EQ(listed[0].id, meta.id);
  EXPECT_EQ(store.readMesh(meta.id), bytes);
  EXPECT_TRUE(fs::is_empty(dir.path / "tmp"));
  // An orphan .mesh (crash before its .json) is invisible.
  const std::string orphan(64, 'a');
  std::ofstream(dir.path / "meshes" / (orphan + ".mesh")) << "partial";
  EXPECT_EQ(store.list().size(), 1u);
  EXPECT_FALSE(store.getMeta(orphan));
  // A torn .json is skipped, not fatal.
  std::ofstream(dir.path / "meshes" / (std::string(64, 'b') + ".json")) << "{\"ver";
  std::vector<std::string> skipped;
  EXPECT_EQ(store.list(&skipped).size(), 1u);
  EXPECT_EQ(skipped.size(), 1u);
  // A .json whose .mesh a concurrent delete removed is not visible, and
  // storing the mesh again restores it.
  fs::remove(dir.path / "meshes" / (meta.id + ".mesh"));
  EXPECT_FALSE(store.getMeta(meta.id));
  EXPECT_TRUE(store.list().empty());
  EXPECT_FALSE(store.put(meta, bytes));
  EXPECT_EQ(store.readMesh(meta.id), bytes);
  EXPECT_TRUE(store.remove(meta.id));
  EXPECT_FALSE(store.remove(meta.id));
  EXPECT_FALSE(store.isCommitted(meta.id));
  EXPECT_TRUE(store.list().empty());
}

TEST(Config, BalancerUrl) {
  const auto plain = parseHttpUrl("http://balancer:8080");
  ASSERT_TRUE(plain);
  EXPECT_EQ(plain->host, "balancer");
  EXPECT_EQ(plain->port, 8080);
  const auto slash = parseHttpUrl("http://10.0.0.7/");
  ASSERT_TRUE(slash);
  EXPECT_EQ(slash->host, "10.0.0.7");
  EXPECT_EQ(slash->port, 80);
  for (const char* bad :
       {"", "http://", "https://lb:443", "lb:80", "http://lb:0", "http://lb:65536", "http://lb:80x",
        "http://lb/v1", "http://user@lb", "http://:80"}) {
    EXPECT_FALSE(parseHttpUrl(bad)) << bad;
  }
}

TEST(ServiceHandlers, UploadAndDistanceWithoutSockets) {
  TempDir dir;
  Config config;
  config.data_dir = dir.path.string();
  Service service(config);
  const core::Mesh mesh = core::icosphere(2);
  const std::string body = core::writeMesh(mesh, core::MeshFormat::kRaw);
  UploadRequest up;
  up.body = body;
  const HttpResponse created = service.uploads().handle(up);
  EXPECT_EQ(created.status, 201);
  const json cj = json::parse(created.body);
  EXPECT_EQ(service.uploads().handle(up).status, 200);

  DistanceRequest q;
  q.mesh_id = cj.at("id");
  q.sets.push_back({core::Source::atVertex(4)});
  const HttpResponse res = service.queries().handle(q, Clock::now());
  ASSERT_EQ(res.status, 200);
  const auto want = core::HeatSolver::prepare(mesh)->distance(q.sets[0]);
  const auto got = json::parse(res.body).at("distances").get<std::vector<double>>();
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_NEAR(got[i], want[i], 1e-12);

  q.sets[0] = {core::Source::atVertex(100000)};
  EXPECT_THROW(service.queries().handle(q, Clock::now()), core::Error);

  // Routing: 404, 405 and an error body with the request ID.
  HttpRequest req;
  req.method = "PATCH";
  req.path = "/v1/meshes";
  req.request_id = "abc";
  auto r = service.handle(req, Clock::now());
  EXPECT_EQ(r.status, 405);
  EXPECT_EQ(r.header("X-Request-Id"), "abc");
  EXPECT_EQ(json::parse(r.body)["error"]["code"], "method_not_allowed");
  req.method = "GET";
  req.path = "/v1/meshes/" + cj.at("id").get<std::string>();
  EXPECT_EQ(service.handle(req, Clock::now()).status, 200);
  req.method = "DELETE";
  EXPECT_EQ(service.handle(req, Clock::now()).status, 204);
  req.method = "GET";
  EXPECT_EQ(service.handle(req, Clock::now()).status, 404);
  EXPECT_EQ(matchRoute("POST", "/v1/meshes/x/distance").path_template, "/v1/meshes/{id}/distance");
  EXPECT_EQ(matchRoute("GET", "/nope").path_template, "unmatched");
  EXPECT_EQ(requestIdFor(std::string("ok-1")), "ok-1");
  EXPECT_NE(requestIdFor(std::string("bad id")), "bad id");
  EXPECT_NE(requestIdFor(std::string(65, 'a')), std::string(65, 'a'));
}

}  // namespace
}  // namespace heatgeo::server
