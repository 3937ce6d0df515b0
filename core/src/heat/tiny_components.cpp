// TinyComponents (tiny_components.h): exact distances on components of a
// few faces.
#include "tiny_components.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "heatgeo/error.h"
#include "heatgeo/mesh.h"
#include "heatgeo/topology.h"
#include "tuning.h"

namespace heatgeo::core::heat {

namespace {

// Whether no edge of `mesh` has more than two faces.
bool edgeManifold(const Mesh& mesh) {
  const std::vector<std::uint64_t> keys = sortedEdgeKeys(mesh.faces);
  for (std::size_t i = 2; i < keys.size(); ++i) {
    if (keys[i] == keys[i - 2]) return false;
  }
  return true;
}

}  // namespace

std::unique_ptr<TinyComponents> TinyComponents::find(const Mesh& mesh) {
  const std::size_t n = mesh.vertices.size();
  if (mesh.faces.empty()) return nullptr;
  // Each tiny component's faces, in the mesh's indices.
  const Components parts = connectedComponents(n, mesh.faces);
  std::vector<std::uint32_t> faces_of(parts.count, 0);
  for (const Triangle& f : mesh.faces) ++faces_of[parts.label[f[0]]];
  std::vector<std::int32_t> component_of(parts.count, -1);
  std::vector<std::vector<std::uint32_t>> components;  // face indices
  for (std::size_t fi = 0; fi < mesh.faces.size(); ++fi) {
    const std::uint32_t label = parts.label[mesh.faces[fi][0]];
    if (faces_of[label] > tuning::kExactComponentFaces) continue;
    if (component_of[label] < 0) {
      component_of[label] = static_cast<std::int32_t>(components.size());
      components.emplace_back();
    }
    components[static_cast<std::size_t>(component_of[label])].push_back(
        static_cast<std::uint32_t>(fi));
  }
  if (components.empty()) return nullptr;
  // Components go into groups of up to tuning::kExactGroupFaces faces, one
  // exact solver each: one per component would cost more than the heat
  // method's own bytes on a soup of separate triangles.
  auto out = std::make_unique<TinyComponents>();
  out->part_of_.assign(n, -1);
  out->local_of_.assign(n, 0);
  out->local_face_.assign(mesh.faces.size(), 0);
  Mesh group;
  auto close = [&] {
    if (group.faces.empty()) return;
    out->parts_.back().exact = std::make_unique<ExactGeodesics>(group);
    group = Mesh{};
  };
  for (const auto& faces : components) {
    Mesh alone;  // the component by itself, to check it
    std::vector<std::uint32_t> local(0);
    for (std::uint32_t fi : faces) {
      Triangle t{};
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t v = mesh.faces[fi][k];
        auto it = std::find(local.begin(), local.end(), v);
        if (it == local.end()) {
          local.push_back(v);
          alone.vertices.push_back(mesh.vertices[v]);
          it = local.end() - 1;
        }
        t[k] = static_cast<std::uint32_t>(it - local.begin());
      }
      alone.faces.push_back(t);
    }
    // Only edge-manifold parts the exact method takes: it treats an edge of
    // three faces as a boundary of each, where the tufted cover crosses it.
    if (!edgeManifold(alone)) continue;
    try {
      validateMesh(alone);
    } catch (const Error&) {  // the heat method's answer stays
      continue;
    }
    if (out->parts_.empty() || group.faces.size() + faces.size() > tuning::kExactGroupFaces) {
      close();
      out->parts_.emplace_back();
    }
    Part& part = out->parts_.back();
    const auto base = static_cast<std::uint32_t>(group.vertices.size());
    for (std::uint32_t v : local) {
      out->part_of_[v] = static_cast<std::int32_t>(out->parts_.size() - 1);
      out->local_of_[v] = static_cast<std::uint32_t>(part.vertices.size());
      part.vertices.push_back(v);
    }
    group.vertices.insert(group.vertices.end(), alone.vertices.begin(), alone.vertices.end());
    for (std::size_t j = 0; j < faces.size(); ++j) {
      out->local_face_[faces[j]] = static_cast<std::uint32_t>(group.faces.size());
      const Triangle& t = alone.faces[j];
      group.faces.push_back({base + t[0], base + t[1], base + t[2]});
    }
  }
  close();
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
