// The tufted Laplacian on a soup version of real meshes (Sharp & Crane 2020,
// Sec. 4): faces duplicated, fins glued on, a third of the faces flipped,
// and that soup split into separate triangles then welded by the STL reader.
// Distances at the input's vertices must stay within half a percentage point
// of mean relative error of the clean mesh's, both against CGAL's exact
// geodesics on the clean mesh.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "exact_geodesics.h"
#include "heatgeo/heat_solver.h"
#include "heatgeo/io.h"
#include "heatgeo/mesh.h"

namespace {

using heatgeo::cgal_oracle::compareDistances;
using heatgeo::cgal_oracle::ExactGeodesics;
using heatgeo::core::HeatSolver;
using heatgeo::core::LaplacianKind;
using heatgeo::core::Mesh;
using heatgeo::core::PrepareOptions;
using heatgeo::core::Source;
using heatgeo::core::Triangle;
using heatgeo::core::Vec3;

Mesh loadMesh(const std::string& name) {
  return heatgeo::core::readMeshFile(std::filesystem::path(HEATGEO_MESH_DIR) / name).mesh;
}

// Every 3rd face reversed, every 7th duplicated, and a fin on every 40th:
// a triangle on the face's first edge out to a new vertex, off the surface
// along the face normal by the edge's length.
Mesh soupOf(const Mesh& clean) {
  Mesh soup = clean;
  for (std::size_t f = 0; f < soup.faces.size(); f += 3)
    std::swap(soup.faces[f][1], soup.faces[f][2]);
  const std::size_t nf = soup.faces.size();
  for (std::size_t f = 0; f < nf; f += 7) soup.faces.push_back(soup.faces[f]);
  for (std::size_t f = 0; f < nf; f += 40) {
    const Triangle t = clean.faces[f];
    const Vec3 &a = clean.vertices[t[0]], &b = clean.vertices[t[1]], &c = clean.vertices[t[2]];
    const Vec3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    Vec3 n{u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    const double nl = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    const double el = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    if (!(nl > 0)) continue;
    soup.vertices.push_back({(a[0] + b[0]) / 2 + n[0] / nl * el, (a[1] + b[1]) / 2 + n[1] / nl * el,
                             (a[2] + b[2]) / 2 + n[2] / nl * el});
    soup.faces.push_back({t[0], t[1], static_cast<std::uint32_t>(soup.vertices.size() - 1)});
  }
  return soup;
}

// The soup split into separate triangles (three vertices of their own
// each, sharing positions only), written as binary STL and read back: the
// STL reader welds corners with bit-identical positions. `index[v]` is clean
// vertex v's index in the result (by its float32 position).
Mesh splitAndWelded(const Mesh& soup, const Mesh& clean, std::vector<std::uint32_t>& index) {
  Mesh split;
  for (const Triangle& t : soup.faces) {
    const auto base = static_cast<std::uint32_t>(split.vertices.size());
    for (std::uint32_t v : t) split.vertices.push_back(soup.vertices[v]);
    split.faces.push_back({base, base + 1, base + 2});
  }
  const Mesh welded =
      heatgeo::core::readMesh(heatgeo::core::writeMesh(split, heatgeo::core::MeshFormat::kStl),
                              heatgeo::core::MeshFormat::kStl)
          .mesh;
  std::map<std::array<float, 3>, std::uint32_t> at;
  for (std::uint32_t v = 0; v < welded.numVertices(); ++v) {
    const Vec3& p = welded.vertices[v];
    at[{static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2])}] = v;
  }
  index.assign(clean.numVertices(), UINT32_MAX);
  for (std::uint32_t v = 0; v < clean.numVertices(); ++v) {
    const Vec3& p = clean.vertices[v];
    const auto it =
        at.find({static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2])});
    if (it != at.end()) index[v] = it->second;
  }
  return welded;
}

class SoupAccuracy : public ::testing::TestWithParam<const char*> {};

TEST_P(SoupAccuracy, TuftedSoupWithinHalfAPointOfCleanMesh) {
  const Mesh clean = loadMesh(GetParam());
  const Mesh soup = soupOf(clean);
  ASSERT_GT(soup.numFaces(), clean.numFaces());
  PrepareOptions clean_options;
  clean_options.laplacian = LaplacianKind::kIntrinsicDelaunay;
  const auto clean_solver = HeatSolver::prepare(clean, clean_options);
  const auto soup_solver = HeatSolver::prepare(soup, PrepareOptions{});  // kAuto
  EXPECT_EQ(soup_solver->stats().laplacian, LaplacianKind::kTufted);
  std::vector<std::uint32_t> index;
  const Mesh welded = splitAndWelded(soup, clean, index);
  ASSERT_EQ(std::count(index.begin(), index.end(), UINT32_MAX), 0)
      << "the welded soup lost a vertex of the clean mesh";
  const auto welded_solver = HeatSolver::prepare(welded, PrepareOptions{});
  ExactGeodesics exact(clean);
  double clean_sum = 0, soup_sum = 0, welded_sum = 0;
  const std::size_t n = clean.numVertices();
  const int count = 3;
  for (int i = 0; i < count; ++i) {
    const auto source = static_cast<std::uint32_t>(i * n / count);
    const std::vector<Source> set{Source::atVertex(source)};
    const std::vector<double> e = exact.distances(set);
    const std::vector<double> dc = clean_solver->distance(set);
    std::vector<double> ds = soup_solver->distance(set);
    ds.resize(n);  // the fins' tips are not vertices of the clean mesh
    const auto c = compareDistances(dc, e);
    const auto s = compareDistances(ds, e);
    EXPECT_EQ(s.nan, 0u);
    EXPECT_EQ(s.mismatched_infinite, 0u);
    clean_sum += c.mean_relative;
    soup_sum += s.mean_relative;
    const std::vector<Source> welded_set{Source::atVertex(index[source])};
    const std::vector<double> dw_all = welded_solver->distance(welded_set);
    std::vector<double> dw(n);
    for (std::size_t v = 0; v < n; ++v) dw[v] = dw_all[index[v]];
    const auto w = compareDistances(dw, e);
    EXPECT_EQ(w.nan, 0u);
    welded_sum += w.mean_relative;
  }
  const double clean_err = clean_sum / count, soup_err = soup_sum / count;
  const double welded_err = welded_sum / count;
  std::printf(
      "%s: clean iDT %.3f%%, soup tufted %.3f%%, split and welded %.3f%% (mean relative vs "
      "exact)\n",
      GetParam(), 100 * clean_err, 100 * soup_err, 100 * welded_err);
  EXPECT_LT(std::abs(soup_err - clean_err), 0.005);
  EXPECT_LT(std::abs(welded_err - clean_err), 0.005);
}

INSTANTIATE_TEST_SUITE_P(Meshes, SoupAccuracy,
                         ::testing::Values("elephant.off", "fandisk.off", "sphere966.off"),
                         [](const auto& param_info) {
                           std::string s = param_info.param;
                           return s.substr(0, s.find('.'));
                         });

}  // namespace
