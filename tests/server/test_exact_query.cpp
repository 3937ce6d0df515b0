// "method" on /distance: exact queries through the handlers (without
// sockets), their limits and errors, and the method every distance response
// reports (JSON "method", binary X-Heatgeo-Method).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "../core/exact_meshes.h"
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
  core::Mesh mesh;

  explicit Fixture(const Limits& limits = {}, core::Mesh m = core::torus(24, 12, 1.0, 0.4))
      : mesh(std::move(m)) {
    config.data_dir = dir.path.string();
    config.limits = limits;
    service = std::make_unique<Service>(config);
    const std::string body = core::writeMesh(mesh, core::MeshFormat::kRaw);
    UploadRequest up;
    up.body = body;
    uploaded = json::parse(service->uploads().handle(up).body);
    id = uploaded.at("id");
  }
  json uploaded;  // the upload's response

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
  req.body = R"({"sources": [0], "method": "auto"})";
  EXPECT_EQ(parseDistanceRequest(req, {}).method, DistanceMethod::kAuto);
  req.body = R"({"sources": [0]})";
  EXPECT_EQ(parseDistanceRequest(req, {}).method, DistanceMethod::kAuto);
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
  EXPECT_EQ(j.at("method"), json({{"name", "exact"}, {"chosen_by", "request"}}));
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
  EXPECT_EQ(body["method"], json({{"name", "exact"}, {"chosen_by", "request"}}));
  // The rows carry the core's exact fields unchanged.
  const core::ExactGeodesics exact(h.mesh);
  const std::vector<double> from3 = exact.distance(std::vector{core::Source::atVertex(3)});
  EXPECT_DOUBLE_EQ(body["distances"][0][1].get<double>(), from3[40]);
  EXPECT_EQ(body["distances"][0][0].get<double>(), 0.0);
}

// Sharp cones (test::sharpCones): the accuracy check finds the heat method
// off their unfolded chords, so `auto` answers exactly.
TEST(ExactQuery, AutoAnswersExactlyWhereTheAccuracyCheckFails) {
  const std::uint32_t count = 25, k = 10, rim = test::kConeVertices * k + 1;
  Fixture f({}, test::sharpCones(count));
  const json& acc = f.uploaded.at("accuracy");
  EXPECT_EQ(acc.at("checked"), true);
  EXPECT_EQ(acc.at("default_method"), "exact");
  EXPECT_EQ(acc.at("sources"), 3);
  EXPECT_GT(acc.at("heat_mean_relative_error").get<double>(), 0.008);

  const std::string from_rim = "{\"sources\": [" + std::to_string(rim) + "]}";
  const HttpResponse res = f.query(from_rim);
  ASSERT_EQ(res.status, 200) << res.body;
  const json j = json::parse(res.body);
  EXPECT_EQ(j.at("method"), json({{"name", "exact"}, {"chosen_by", "auto"}}));
  const json& d = j.at("distances");
  EXPECT_EQ(d.at(rim).get<double>(), 0.0);
  for (std::uint32_t i = 1; i < test::kConeSides; ++i) {
    EXPECT_NEAR(d.at(rim + i).get<double>(), test::coneDistance(k, count, 0, i), 1e-9) << i;
  }
  EXPECT_TRUE(d.at(0).is_null()) << d.at(0);  // another cone: unreachable

  // Asked for, the heat method answers, and misses the chords by more than 5%.
  const json heat =
      json::parse(f.query(from_rim.substr(0, from_rim.size() - 1) + R"(, "method": "heat"})").body);
  EXPECT_EQ(heat.at("method").at("name"), "heat");
  EXPECT_EQ(heat.at("method").at("chosen_by"), "request");
  double worst = 0;
  for (std::uint32_t i = 1; i < test::kConeSides; ++i) {
    const double truth = test::coneDistance(k, count, 0, i);
    worst = std::max(worst, std::abs(heat.at("distances").at(rim + i).get<double>() - truth) / truth);
  }
  EXPECT_GT(worst, 0.05);

  // A table and a path follow the same default.
  const std::string pair = "[" + std::to_string(rim + 3) + "], \"targets\": [" +
                           std::to_string(rim + 40) + "]}";
  const json table = json::parse(f.query("{\"sources\": " + pair, false, "table").body);
  EXPECT_EQ(table.at("method").at("chosen_by"), "auto");
  EXPECT_NEAR(table.at("distances").at(0).at(0).get<double>(), test::coneDistance(k, count, 3, 40),
              1e-9);
  const HttpResponse path = f.query("{\"source\": " + std::to_string(rim) + ", \"targets\": [" +
                                        std::to_string(rim + 36) + "]}",
                                    false, "path");
  ASSERT_EQ(path.status, 200) << path.body;
  EXPECT_EQ(json::parse(path.body).at("method").at("name"), "exact");
}

TEST(ExactQuery, AutoKeepsTheHeatMethodWhereTheCheckPasses) {
  Fixture f({}, core::icosphere(4));  // 2562 vertices, in the check's range
  const json& acc = f.uploaded.at("accuracy");
  EXPECT_EQ(acc.at("checked"), true);
  EXPECT_EQ(acc.at("default_method"), "heat");
  EXPECT_LE(acc.at("heat_mean_relative_error").get<double>(), 0.008);
  const json j = json::parse(f.query(R"({"sources": [0]})").body);
  EXPECT_EQ(j.at("method").at("name"), "heat");
  EXPECT_EQ(j.at("method").at("chosen_by"), "auto");
  // Great-circle distances on the unit sphere (the polyhedron is within
  // 0.3% of it at this level): the trusted heat method is within 1%.
  const core::Vec3 p = f.mesh.vertices[0];
  double sum = 0;
  std::size_t counted = 0;
  for (std::size_t v = 1; v < f.mesh.vertices.size(); ++v) {
    const core::Vec3& q = f.mesh.vertices[v];
    const double c = (p[0] * q[0] + p[1] * q[1] + p[2] * q[2]) /
                     std::sqrt((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) *
                               (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]));
    const double truth = std::acos(std::clamp(c, -1.0, 1.0));
    sum += std::abs(j.at("distances").at(v).get<double>() - truth) / truth;
    ++counted;
  }
  EXPECT_LT(sum / static_cast<double>(counted), 0.01);

  // Under --exact-max-vertices auto cannot answer exactly: the default is heat.
  Limits small;
  small.exact_max_vertices = 1000;
  Fixture g(small, test::sharpCones(25));
  EXPECT_EQ(g.uploaded.at("accuracy").at("default_method"), "heat");
  EXPECT_EQ(json::parse(g.query(R"({"sources": [0]})").body).at("method").at("name"), "heat");
}

}  // namespace
}  // namespace heatgeo::server
