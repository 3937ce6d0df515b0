// /table's streamed body without sockets: the response's stream yields one
// piece per chunk of rows, the pieces hold the rows of a reference solver's
// batch, and a sink that refuses a piece ends the stream.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "heatgeo/generators.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/io.h"
#include "heatgeo/server/service.h"

namespace heatgeo::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct TempDir {
  fs::path path;
  TempDir() {
    char tmpl[] = "/tmp/heatgeo-table-XXXXXX";
    path = ::mkdtemp(tmpl);
  }
  ~TempDir() { fs::remove_all(path); }
};

struct Fixture {
  TempDir dir;
  Config config;
  std::unique_ptr<Service> service;
  std::string id;
  core::Mesh mesh = core::icosphere(3);

  Fixture() {
    config.data_dir = dir.path.string();
    config.limits.table_chunk = 4;
    service = std::make_unique<Service>(config);
    const std::string body = core::writeMesh(mesh, core::MeshFormat::kRaw);
    UploadRequest up;
    up.body = body;
    id = json::parse(service->uploads().handle(up).body)["id"];
  }

  HttpResponse table(const json& payload, bool binary) {
    HttpRequest req;
    req.method = "POST";
    req.path = "/v1/meshes/" + id + "/table";
    req.request_id = "test";
    req.body = payload.dump();
    if (binary) req.headers["accept"] = "application/octet-stream";
    return service->handle(req, std::chrono::steady_clock::now());
  }
};

TEST(TableStream, OnePieceAChunkHoldingTheBatchRows) {
  Fixture f;
  std::vector<std::uint32_t> rows{0, 5, 9, 40, 77, 100, 200, 300, 400, 641};
  const std::vector<std::uint32_t> cols{1, 2, 3, 500};
  const HttpResponse res = f.table({{"sources", rows}, {"targets", cols}}, true);
  ASSERT_EQ(res.status, 200) << res.body;
  ASSERT_TRUE(res.stream);
  EXPECT_TRUE(res.body.empty());
  EXPECT_EQ(res.header("X-Heatgeo-Rows"), "10");
  EXPECT_EQ(res.header("X-Heatgeo-Cols"), "4");
  std::vector<std::string> pieces;
  EXPECT_TRUE(res.stream([&](std::string_view p) {
    pieces.emplace_back(p);
    return true;
  }));
  ASSERT_EQ(pieces.size(), 3u);  // 4 + 4 + 2 rows
  std::string all;
  for (const auto& p : pieces) all += p;
  ASSERT_EQ(all.size(), 4 * rows.size() * cols.size());

  const auto reference = core::HeatSolver::prepare(f.mesh);
  std::vector<std::vector<core::Source>> sets;
  for (auto r : rows) sets.push_back({core::Source::atVertex(r)});
  const auto fields = reference->distanceBatch(sets);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    for (std::size_t j = 0; j < cols.size(); ++j) {
      float got = 0;
      std::memcpy(&got, all.data() + 4 * (i * cols.size() + j), 4);
      EXPECT_NEAR(got, fields[i][cols[j]], 1e-6 * (1 + fields[i][cols[j]])) << i << " " << j;
    }
  }
}

TEST(TableStream, JsonPiecesMakeOneDocument) {
  Fixture f;
  const HttpResponse res = f.table({{"sources", {0, 1, 2, 3, 4, 5}}}, false);
  ASSERT_TRUE(res.stream);
  std::string all;
  EXPECT_TRUE(res.stream([&](std::string_view p) {
    all += p;
    return true;
  }));
  const json j = json::parse(all);
  EXPECT_EQ(j["rows"], 6);
  EXPECT_EQ(j["cols"], 6);
  ASSERT_EQ(j["distances"].size(), 6u);
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(j["distances"][i][i], 0.0);
}

TEST(TableStream, ARefusingSinkEndsTheStream) {
  Fixture f;
  const HttpResponse res = f.table({{"sources", {0, 1, 2, 3, 4, 5, 6, 7, 8, 9}}}, true);
  ASSERT_TRUE(res.stream);
  int calls = 0;
  EXPECT_FALSE(res.stream([&](std::string_view) { return ++calls < 2; }));
  EXPECT_EQ(calls, 2);  // the second piece was refused; no third was solved
}

}  // namespace
}  // namespace heatgeo::server
