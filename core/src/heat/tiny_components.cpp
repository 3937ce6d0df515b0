// TinyComponents (tiny_components.h): exact distances on components of a
// few faces.
#include "tiny_components.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>

#include "heatgeo/error.h"
#include "tuning.h"

namespace heatgeo::core::heat {

namespace {

std::uint32_t findRoot(std::vector<std::uint32_t>& parent, std::uint32_t v) {
  while (parent[v] != v) {
    parent[v] = parent[parent[v]];
    v = parent[v];
  }
  return v;
}

// Whether no edge of `mesh` has more than two faces.
bool edgeManifold(const Mesh& mesh) {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  for (const Triangle& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) edges.emplace_back(std::minmax(f[k], f[(k + 1) % 3]));
  }
  std::sort(edges.begin(), edges.end());
  for (std::size_t i = 2; i < edges.size(); ++i) {
    if (edges[i] == edges[i - 2]) return false;
  }
  return true;
}

}  // namespace

std::unique_ptr<TinyComponents> TinyComponents::find(const Mesh& mesh) {
  const std::size_t n = mesh.vertices.size();
  if (mesh.faces.empty()) return nullptr;
  std::vector<std::uint32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0u);
  for (const Triangle& f : mesh.faces) {
    for (int k = 1; k < 3; ++k) {
      const std::uint32_t a = findRoot(parent, f[0]), b = findRoot(parent, f[k]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  std::vector<std::uint32_t> faces_of(n, 0);
  for (const Triangle& f : mesh.faces) ++faces_of[findRoot(parent, f[0])];
  auto out = std::make_unique<TinyComponents>();
  out->part_of_.assign(n, -1);
  out->local_of_.assign(n, 0);
  std::vector<std::int32_t> part_of_root(n, -1);
  std::vector<Mesh> meshes;
  for (std::size_t fi = 0; fi < mesh.faces.size(); ++fi) {
    const Triangle& f = mesh.faces[fi];
    const std::uint32_t root = findRoot(parent, f[0]);
    if (faces_of[root] > tuning::kExactComponentFaces) continue;
    if (part_of_root[root] < 0) {
      part_of_root[root] = static_cast<std::int32_t>(out->parts_.size());
      out->parts_.emplace_back();
      meshes.emplace_back();
    }
    const auto p = static_cast<std::size_t>(part_of_root[root]);
    Triangle local{};
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = f[k];
      if (out->part_of_[v] < 0) {
        out->part_of_[v] = part_of_root[root];
        out->local_of_[v] = static_cast<std::uint32_t>(out->parts_[p].vertices.size());
        out->parts_[p].vertices.push_back(v);
        meshes[p].vertices.push_back(mesh.vertices[v]);
      }
      local[k] = out->local_of_[v];
    }
    if (out->local_face_.empty()) out->local_face_.assign(mesh.faces.size(), 0);
    out->local_face_[fi] = static_cast<std::uint32_t>(meshes[p].faces.size());
    meshes[p].faces.push_back(local);
  }
  // Only edge-manifold parts the exact method takes: it treats an edge of
  // three faces as a boundary of each, where the tufted cover crosses it.
  std::size_t kept = 0;
  for (std::size_t p = 0; p < out->parts_.size(); ++p) {
    Part& part = out->parts_[p];
    if (edgeManifold(meshes[p])) {
      try {
        part.exact = std::make_unique<ExactGeodesics>(meshes[p]);
      } catch (const Error&) {  // fails validateMesh: the heat method's answer stays
      }
    }
    for (std::uint32_t v : part.vertices) {
      out->part_of_[v] = part.exact ? static_cast<std::int32_t>(kept) : -1;
    }
    if (!part.exact) continue;
    if (kept != p) out->parts_[kept] = std::move(part);
    ++kept;
  }
  out->parts_.resize(kept);
  if (out->parts_.empty()) return nullptr;
  return out;
}

std::vector<std::pair<std::int32_t, std::vector<double>>> TinyComponents::fieldsOf(
    const Mesh& mesh, const std::vector<Source>& set) const {
  std::vector<std::pair<std::int32_t, std::vector<Source>>> by_part;
  for (const Source& s : set) {
    const std::uint32_t corner =
        s.kind == Source::Kind::kVertex ? s.vertex : mesh.faces[s.point.face][0];
    const std::int32_t p = part_of_[corner];
    if (p < 0) continue;
    auto it = std::find_if(by_part.begin(), by_part.end(),
                           [p](const auto& e) { return e.first == p; });
    if (it == by_part.end()) it = by_part.insert(by_part.end(), {p, {}});
    it->second.push_back(s.kind == Source::Kind::kVertex
                             ? Source::atVertex(local_of_[s.vertex])
                             : Source::atPoint(local_face_[s.point.face], s.point.bary));
  }
  std::vector<std::pair<std::int32_t, std::vector<double>>> out;
  for (const auto& [p, sources] : by_part) {
    out.emplace_back(p, parts_[static_cast<std::size_t>(p)].exact->distance(sources));
  }
  return out;
}

void TinyComponents::patchFields(const Mesh& mesh, std::span<const std::vector<Source>> sets,
                                 std::span<std::vector<double>> fields) const {
  for (std::size_t c = 0; c < sets.size(); ++c) {
    for (const auto& [p, d] : fieldsOf(mesh, sets[c])) {
      const Part& part = parts_[static_cast<std::size_t>(p)];
      for (std::size_t i = 0; i < part.vertices.size(); ++i) fields[c][part.vertices[i]] = d[i];
    }
  }
}

void TinyComponents::patchTable(const Mesh& mesh, std::span<const std::vector<Source>> sets,
                                std::span<const Source> targets, double* table) const {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (std::size_t c = 0; c < sets.size(); ++c) {
    for (const auto& [p, d] : fieldsOf(mesh, sets[c])) {
      for (std::size_t j = 0; j < targets.size(); ++j) {
        const Source& t = targets[j];
        const bool vertex = t.kind == Source::Kind::kVertex;
        const Triangle corners = vertex ? Triangle{t.vertex, t.vertex, t.vertex}
                                        : mesh.faces[t.point.face];
        if (part_of_[corners[0]] != p) continue;
        // As HeatSolver::evaluate mixes a point's corners.
        const std::array<double, 3> w = vertex ? std::array<double, 3>{1, 0, 0} : t.point.bary;
        double value = 0;
        for (int k = 0; k < 3; ++k) {
          if (w[k] != 0) value += w[k] * d[local_of_[corners[k]]];
        }
        const double sum = w[0] + w[1] + w[2];
        table[c * targets.size() + j] = std::isfinite(value) ? value / sum : kInf;
      }
    }
  }
}

std::size_t TinyComponents::bytesHeld() const {
  std::size_t bytes = sizeof(*this) + (part_of_.size() + local_of_.size() + local_face_.size()) * 4;
  for (const Part& part : parts_) bytes += part.vertices.size() * 4 + part.exact->bytesHeld();
  return bytes;
}

}  // namespace heatgeo::core::heat
