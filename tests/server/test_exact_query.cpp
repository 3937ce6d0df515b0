// "method" on /distance: exact queries through the handlers (without
// sockets), their limits and errors, and the method every distance response
// reports (JSON "method", binary X-Heatgeo-Method).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "heatgeo/exact_geodesics.h"
#include "heatgeo/generators.h"
#include "heatgeo/io.h"
#include "heatgeo/server/api_error.h"
#include "heatgeo/server/mesh_id.h"
#include "heatgeo/server/requests.h"
#include "heatgeo/server/service.h"

namespace heatgeo::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct TempDir {
  fs::path path;
  TempDir() {
    char tmpl[] = "/tmp/heatgeo-exact-XXXXXX";
    path = ::mkdtemp(tmpl);
  }
  ~TempDir() { fs::remove_all(path); }
};

// A service with one uploaded mesh, queried through Service::handle.
struct Fixture {
  TempDir dir;
  Config config;
  std::unique_ptr<Service> service;
  std::string id;
  core::Mesh mesh = core::torus(24, 12, 1.0, 0.4);

  explicit Fixture(const Limits& limits = {}) {
    config.data_dir = dir.path.string();
    config.limits = limits;
    service = std::make_unique<Service>(config);
    const std::string body = core::writeMesh(mesh, core::MeshFormat::kRaw);
    UploadRequest up;
    up.body = body;
    id = json::parse(service->uploads().handle(up).body).at("id");
  }

  HttpResponse query(const std::string& body, bool binary = false,
                     const std::string& what = "distance") {
    HttpRequest req;
    req.method = "POST";
    req.path = "/v1/meshes/" + id + "/" + what;
    req.request_id = "t";
    req.headers["content-type"] = "application/json";
    if (binary) req.headers["accept"] = "application/octet-stream";
    req.body = body;
    return service->handle(req, Clock::now());
  }
};

TEST(ExactQuery, ParsesMethod) {
  HttpRequest req;
  req.body = R"({"sources": [0], "method": "exact"})";
  EXPECT_EQ(parseDistanceRequest(req, {}).method, DistanceMethod::kExact);
  req.body = R"({"sources": [0], "method": "heat"})";
  EXPECT_EQ(parseDistanceRequest(req, {}).method, DistanceMethod::kHeat);
  req.body = R"({"sources": [0]})";
  EXPECT_EQ(parseDistanceRequest(req, {}).method, DistanceMethod::kHeat);
  for (const char* bad : {R"({"sources": [0], "method": "fast"})",
                          R"({"sources": [0], "method": 1})"}) {
    req.body = bad;
    try {
      parseDistanceRequest(req, {});
      ADD_FAILURE() << bad;
    } catch (const ApiError& e) {
      EXPECT_EQ(e.status(), 400);
      EXPECT_NE(std::string(e.what()).find("method"), std::string::npos);
    }
  }
}

TEST(ExactQuery, ExactDistancesAndTheirMethod) {
  Fixture f;
  const core::ExactGeodesics exact(f.mesh);
  const std::vector<core::Source> set{core::Source::atVertex(3)};
  const auto want = exact.distance(set);
  const HttpResponse res = f.query(R"({"sources": [3], "method": "exact"})");
  ASSERT_EQ(res.status, 200) << res.body;
  const json j = json::parse(res.body);
  EXPECT_EQ(j.at("method"), json({{"name", "exact"}}));
  const auto got = j.at("distances").get<std::vector<double>>();
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_DOUBLE_EQ(got[i], want[i]);

  // Batches: one exact run per set.
  const HttpResponse batch = f.query(R"({"source_sets": [[3], [7, 9]], "method": "exact"})");
  ASSERT_EQ(batch.status, 200) << batch.body;
  const json b = json::parse(batch.body);
  const std::vector<core::Source> two{core::Source::atVertex(7), core::Source::atVertex(9)};
  const auto want2 = exact.distance(two);
  const auto got2 = b.at("fields").at(1).at("distances").get<std::vector<double>>();
  for (std::size_t i = 0; i < got2.size(); ++i) EXPECT_DOUBLE_EQ(got2[i], want2[i]);

  const HttpResponse bin = f.query(R"({"sources": [3], "method": "exact"})", true);
  ASSERT_EQ(bin.status, 200);
  EXPECT_EQ(bin.header("X-Heatgeo-Method"), "exact");
}

TEST(ExactQuery, HeatResponsesNameLaplacianAndTimeStep) {
  Fixture f;
  const auto solver = core::HeatSolver::prepare(f.mesh);
  const HttpResponse res = f.query(R"({"sources": [3]})");
  ASSERT_EQ(res.status, 200) << res.body;
  const json m = json::parse(res.body).at("method");
  EXPECT_EQ(m.at("name"), "heat");
  EXPECT_EQ(m.at("laplacian"), std::string(laplacianName(solver->stats().laplacian)));
  EXPECT_DOUBLE_EQ(m.at("time_step").get<double>(), solver->stats().time_step);
  const HttpResponse bin = f.query(R"({"sources": [3]})", true);
  const auto header = bin.header("X-Heatgeo-Method");
  ASSERT_TRUE(header.has_value());
  EXPECT_EQ(header->rfind("heat; laplacian=" + m.at("laplacian").get<std::string>() +
                              "; time_step=",
                          0),
            0u)
      << *header;
}

TEST(ExactQuery, LimitsGiveClearErrors) {
  Limits small;
  small.exact_max_vertices = 10;
  Fixture f(small);
  HttpResponse res = f.query(R"({"sources": [3], "method": "exact"})");
  EXPECT_EQ(res.status, 413);
  EXPECT_EQ(json::parse(res.body)["error"]["code"], "too_large");
  EXPECT_NE(json::parse(res.body)["error"]["message"].get<std::string>().find(
                "--exact-max-vertices"),
            std::string::npos);
  EXPECT_EQ(f.query(R"({"sources": [3]})").status, 200);  // heat is not limited so

  // A time limit of a nanosecond has passed when the run first polls.
  Limits quick;
  quick.exact_timeout_ms = 1e-6;
  Fixture g(quick);
  res = g.query(R"({"sources": [3], "method": "exact"})");
  EXPECT_EQ(res.status, 504);
  EXPECT_EQ(json::parse(res.body)["error"]["code"], "exact_timeout");
  EXPECT_EQ(g.query(R"({"sources": [100000], "method": "exact"})").status, 422);
}

TEST(ExactQuery, TablesKeepTheExactLimits) {
  Limits small;
  small.exact_max_vertices = 10;
  Fixture f(small);
  HttpResponse res = f.query(R"({"sources": [3, 4], "method": "exact"})", false, "table");
  EXPECT_EQ(res.status, 413);
  EXPECT_EQ(json::parse(res.body)["error"]["code"], "too_large");
  EXPECT_EQ(f.query(R"({"sources": [3, 4]})", false, "table").status, 200);

  // The whole table shares one time limit, and runs out of it before the
  // status is sent: a 504, not a cut body.
  Limits quick;
  quick.exact_timeout_ms = 1e-6;
  Fixture g(quick);
  res = g.query(R"({"sources": [3, 4, 5], "method": "exact"})", false, "table");
  EXPECT_EQ(res.status, 504);
  EXPECT_EQ(json::parse(res.body)["error"]["code"], "exact_timeout");
  EXPECT_FALSE(res.stream);

  Fixture h;
  res = h.query(R"({"sources": [3, 40], "method": "exact"})", false, "table");
  ASSERT_EQ(res.status, 200);
  EXPECT_FALSE(res.stream);
  const json body = json::parse(res.body);
  EXPECT_EQ(body["method"], json({{"name", "exact"}}));
  // The rows carry the core's exact fields unchanged.
  const core::ExactGeodesics exact(h.mesh);
  const std::vector<double> from3 = exact.distance(std::vector{core::Source::atVertex(3)});
  EXPECT_DOUBLE_EQ(body["distances"][0][1].get<double>(), from3[40]);
  EXPECT_EQ(body["distances"][0][0].get<double>(), 0.0);
}

}  // namespace
}  // namespace heatgeo::server
