// The corridor check of a geodesic path (geodesic_path.h, step 4): the heat
// field chooses between routes round a saddle vertex or a hole only to its
// own error, so the candidates' faces, grown by tuning::kPathCorridorRings
// rings of neighbours, become a submesh on which exact distances (Chen-Han /
// Xin-Wang window propagation, exact_geodesics.h) choose instead. The trace
// and straightening run there, and the result is mapped back to input faces.
#include <algorithm>
#include <unordered_map>
#include <unordered_set>

#include "heatgeo/exact_geodesics.h"
#include "path/path_internal.h"
#include "tuning.h"

namespace heatgeo::core::path {

namespace {

// The submesh of some input faces, with maps both ways.
struct Corridor {
  Mesh mesh;
  std::vector<std::uint32_t> input_face;                       // submesh face -> input face
  std::unordered_map<std::uint32_t, std::uint32_t> face_of;    // input face -> submesh face
  std::unordered_map<std::uint32_t, std::uint32_t> vertex_of;  // input vertex -> submesh vertex
};

// `faces` (deduplicated) grown by `rings` rings: each ring adds every face
// touching a vertex of the faces added by the ring before.
std::vector<std::uint32_t> grow(const Topology& topo, std::vector<std::uint32_t> faces, int rings) {
  std::unordered_set<std::uint32_t> have(faces.begin(), faces.end());
  std::unordered_set<std::uint32_t> vertices_seen;
  std::size_t frontier = 0;
  for (int ring = 0; ring < rings; ++ring) {
    const std::size_t end = faces.size();
    for (std::size_t i = frontier; i < end; ++i) {
      for (std::uint32_t v : topo.mesh.faces[faces[i]]) {
        if (!vertices_seen.insert(v).second) continue;
        for (std::uint32_t f : topo.facesAround(v)) {
          if (have.insert(f).second) faces.push_back(f);
        }
      }
    }
    frontier = end;
  }
  return faces;
}

Corridor submesh(const Topology& topo, std::span<const std::uint32_t> faces) {
  Corridor c;
  c.input_face.assign(faces.begin(), faces.end());
  c.mesh.faces.reserve(faces.size());
  for (std::uint32_t f : faces) {
    c.face_of.emplace(f, static_cast<std::uint32_t>(c.mesh.faces.size()));
    Triangle t{};
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = topo.mesh.faces[f][k];
      const auto [it, added] =
          c.vertex_of.emplace(v, static_cast<std::uint32_t>(c.mesh.vertices.size()));
      if (added) c.mesh.vertices.push_back(topo.mesh.vertices[v]);
      t[k] = it->second;
    }
    c.mesh.faces.push_back(t);  // corners in the input's order: weights carry over
  }
  return c;
}

// An input edge the path may not cross (boundary or nonmanifold) stays so in
// the submesh, where a nonmanifold edge can keep just two of its faces.
void keepClosed(const Topology& topo, const Corridor& c, Topology& sub) {
  for (std::uint32_t f = 0; f < c.mesh.faces.size(); ++f) {
    for (int i = 0; i < 3; ++i) {
      const std::uint32_t g = sub.opposite[f][i];
      if (g == kNone || topo.opposite[c.input_face[f]][i] != kNone) continue;
      for (int j = 0; j < 3; ++j) {
        if (sub.opposite[g][j] == f) sub.opposite[g][j] = kNone;
      }
      sub.opposite[f][i] = kNone;
      sub.open_fan[c.mesh.faces[f][(i + 1) % 3]] = 1;
      sub.open_fan[c.mesh.faces[f][(i + 2) % 3]] = 1;
    }
  }
}

// An input end in submesh indices; nullopt when the corridor lacks it.
std::optional<Endpoint> mapEnd(const Corridor& c, const Topology& sub, const Endpoint& e) {
  Endpoint out = e;
  if (e.vertex != kNone) {
    const auto v = c.vertex_of.find(e.vertex);
    if (v == c.vertex_of.end()) return std::nullopt;
    out.vertex = v->second;
    out.face = sub.facesAround(out.vertex)[0];
    out.bary = {0, 0, 0};
    out.bary[static_cast<std::size_t>(sub.cornerOf(out.face, out.vertex))] = 1;
    return out;
  }
  const auto f = c.face_of.find(e.face);
  if (f == c.face_of.end()) return std::nullopt;
  out.face = f->second;
  return out;
}

Source asSource(const Endpoint& e) {
  return e.vertex != kNone ? Source::atVertex(e.vertex) : Source::atPoint(e.face, e.bary);
}

}  // namespace

std::optional<GeodesicPath> corridorPath(const Topology& topo,
                                         std::span<const std::vector<std::uint32_t>> strips,
                                         const Endpoint& source, const Endpoint& target) {
  std::vector<std::uint32_t> faces;
  std::unordered_set<std::uint32_t> have;
  for (const std::vector<std::uint32_t>& strip : strips) {
    for (std::uint32_t f : strip) {
      if (have.insert(f).second) faces.push_back(f);
    }
  }
  if (faces.empty()) return std::nullopt;
  faces = grow(topo, std::move(faces), tuning::kPathCorridorRings);
  const Corridor c = submesh(topo, faces);
  Topology sub(c.mesh);
  keepClosed(topo, c, sub);
  const std::optional<Endpoint> s = mapEnd(c, sub, source);
  const std::optional<Endpoint> t = mapEnd(c, sub, target);
  if (!s || !t) return std::nullopt;  // the strips hold both ends: not reached
  const Source from = asSource(*s);
  const std::vector<double> field =
      ExactGeodesics(c.mesh).distance(std::span<const Source>(&from, 1));
  std::vector<std::uint32_t> strip = traceStrip(sub, field, *s, *t);
  if (strip.empty()) return std::nullopt;
  std::reverse(strip.begin(), strip.end());
  GeodesicPath p = straighten(sub, strip, *s, *t);
  for (PathPoint& q : p.points) q.point.face = c.input_face[q.point.face];
  return p;
}

}  // namespace heatgeo::core::path
