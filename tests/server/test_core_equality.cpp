// The server's answers equal the core's: the same mesh is uploaded over real
// HTTP to the real binary and prepared here with HeatSolver, and distances
// (JSON and float32, vertex and point sources, targets, batches, options)
// are compared.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "heatgeo/generators.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/io.h"
#include "server_process.h"

namespace heatgeo::test {
namespace {

using nlohmann::json;

std::vector<double> jsonDistances(const json& a) {
  std::vector<double> out;
  for (const auto& x : a) {
    out.push_back(x.is_null() ? std::numeric_limits<double>::infinity() : x.get<double>());
  }
  return out;
}

void expectSame(const std::vector<double>& got, const std::vector<double>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    if (std::isinf(want[i])) {
      EXPECT_TRUE(std::isinf(got[i])) << i;
    } else {
      // Same mesh bits, same solver: equal to rounding of the decimal output.
      EXPECT_NEAR(got[i], want[i], 1e-12 * std::max(1.0, std::abs(want[i]))) << i;
    }
  }
}

std::string uploadRaw(ServerProcess& server, const core::Mesh& mesh, const std::string& query) {
  const auto r =
      server.request("POST", "/v1/meshes" + query, core::writeMesh(mesh, core::MeshFormat::kRaw),
                     {{"Content-Type", "application/octet-stream"}});
  EXPECT_EQ(r.status, 201) << r.body;
  return json::parse(r.body).at("id").get<std::string>();
}

TEST(ServerCoreEquality, DistancesMatchHeatSolver) {
  ServerProcess server;
  const core::Mesh torus = core::torus(32, 12);
  const core::Mesh square = core::irregularSquare(14);
  const core::Mesh parts = core::concatenate(core::icosphere(2), core::grid(5, 5));

  struct Case {
    const core::Mesh* mesh;
    std::string query;
    core::PrepareOptions options;
  };
  core::PrepareOptions neumann;
  neumann.boundary = core::BoundaryCondition::kNeumann;
  neumann.time_factor = 2.5;
  core::PrepareOptions cotan;
  cotan.laplacian = core::LaplacianKind::kCotan;
  // Refinement inserts vertices here (slivers): the server must still answer
  // at the input's vertices only, as the core does.
  const core::Mesh slivers = core::addSlivers(core::irregularSquare(14), 0.5, 3);
  core::PrepareOptions refined;
  refined.laplacian = core::LaplacianKind::kIntrinsicDelaunayRefined;
  const std::vector<Case> cases{{&torus, "", {}},
                                {&square, "", {}},
                                {&square, "?boundary=neumann&time_factor=2.5", neumann},
                                {&square, "?laplacian=cotan", cotan},
                                {&slivers, "?laplacian=intrinsic_delaunay_refined", refined},
                                {&parts, "?format=raw", {}}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.query);
    const std::string id = uploadRaw(server, *c.mesh, c.query);
    const auto solver = core::HeatSolver::prepare(*c.mesh, c.options);
    const std::string path = "/v1/meshes/" + id + "/distance";

    const std::vector<core::Source> sources{core::Source::atVertex(3),
                                            core::Source::atPoint(7, {0.2, 0.3, 0.5})};
    const auto want = solver->distance(sources);
    const std::string body = R"({"sources": [3, {"face": 7, "bary": [0.2, 0.3, 0.5]}]})";

    auto r = server.request("POST", path, body, {{"Content-Type", "application/json"}});
    ASSERT_EQ(r.status, 200) << r.body;
    const json j = json::parse(r.body);
    expectSame(jsonDistances(j.at("distances")), want);

    r = server.request("POST", path, body, {{"Accept", "application/octet-stream"}});
    ASSERT_EQ(r.status, 200);
    ASSERT_EQ(r.body.size(), 4 * want.size());
    for (std::size_t i = 0; i < want.size(); ++i) {
      float f;
      std::memcpy(&f, r.body.data() + 4 * i, 4);
      EXPECT_EQ(std::bit_cast<std::uint32_t>(f),
                std::bit_cast<std::uint32_t>(static_cast<float>(want[i])))
          << i;
    }

    // Targets: vertices and a surface point (HeatSolver::evaluate).
    r = server.request("POST", path,
                       R"({"sources": [3, {"face": 7, "bary": [0.2, 0.3, 0.5]}],
                           "targets": [0, 5, {"face": 1, "bary": [1, 2, 3]}]})");
    ASSERT_EQ(r.status, 200) << r.body;
    const auto at = jsonDistances(json::parse(r.body).at("distances"));
    expectSame(at, {want[0], want[5],
                    solver->evaluate(want, core::SurfacePoint{1, {1.0 / 6, 2.0 / 6, 3.0 / 6}})});

    // Batches equal distanceBatch.
    const std::vector<std::vector<core::Source>> sets{
        {core::Source::atVertex(0)}, {core::Source::atVertex(1), core::Source::atVertex(9)}};
    const auto batch = solver->distanceBatch(sets);
    r = server.request("POST", path, R"({"source_sets": [[0], [1, 9]]})");
    ASSERT_EQ(r.status, 200) << r.body;
    const json jb = json::parse(r.body);
    ASSERT_EQ(jb.at("fields").size(), 2u);
    for (std::size_t k = 0; k < 2; ++k) {
      expectSame(jsonDistances(jb.at("fields")[k].at("distances")), batch[k]);
    }
  }
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace heatgeo::test
