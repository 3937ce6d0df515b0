// The topology geodesic paths walk: face neighbours across manifold edges,
// corner angles and the faces around each vertex.
#include "heatgeo/topology.h"

#include <algorithm>
#include <numbers>

#include "path/path_internal.h"

namespace heatgeo::core::path {

namespace {

double angleAt(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 u = sub(a, p), w = sub(b, p);
  return std::atan2(norm(cross(u, w)), dot(u, w));
}

}  // namespace

Topology::Topology(const Mesh& m) : mesh(m) {
  const std::size_t nf = m.faces.size(), nv = m.vertices.size();
  opposite.assign(nf, {kNone, kNone, kNone});
  open_fan.assign(nv, 0);
  const SortedHalfedges sides = sortedHalfedges(m.faces);
  for (std::size_t i = 0; i < sides.keys.size();) {
    std::size_t j = i + 1;
    while (j < sides.keys.size() && sides.keys[j] == sides.keys[i]) ++j;
    const std::uint32_t a = static_cast<std::uint32_t>(sides.keys[i] >> 32);
    const std::uint32_t b = static_cast<std::uint32_t>(sides.keys[i] & 0xffffffffu);
    if (j - i == 2) {
      // Slot 3f + k is the side from corner k to k + 1: opposite corner k + 2.
      const std::uint32_t s = sides.slots[i], t = sides.slots[i + 1];
      opposite[s / 3][(s % 3 + 2) % 3] = t / 3;
      opposite[t / 3][(t % 3 + 2) % 3] = s / 3;
    } else {
      open_fan[a] = open_fan[b] = 1;
    }
    i = j;
  }
  corner_angle.resize(nf);
  angle_sum.assign(nv, 0.0);
  vertex_face_start.assign(nv + 1, 0);
  for (std::size_t f = 0; f < nf; ++f) {
    const Triangle& t = m.faces[f];
    for (int k = 0; k < 3; ++k) {
      const double a =
          angleAt(m.vertices[t[k]], m.vertices[t[(k + 1) % 3]], m.vertices[t[(k + 2) % 3]]);
      corner_angle[f][k] = a;
      angle_sum[t[k]] += a;
      ++vertex_face_start[t[k] + 1];
    }
  }
  for (std::size_t v = 0; v < nv; ++v) vertex_face_start[v + 1] += vertex_face_start[v];
  vertex_faces.resize(vertex_face_start[nv]);
  std::vector<std::uint32_t> fill(vertex_face_start.begin(), vertex_face_start.end() - 1);
  for (std::size_t f = 0; f < nf; ++f) {
    for (std::uint32_t v : m.faces[f]) vertex_faces[fill[v]++] = static_cast<std::uint32_t>(f);
  }
}

Vec3 Topology::position(std::uint32_t f, const std::array<double, 3>& b) const {
  const Triangle& t = mesh.faces[f];
  Vec3 p{0, 0, 0};
  for (int k = 0; k < 3; ++k) {
    for (int c = 0; c < 3; ++c) p[c] += b[k] * mesh.vertices[t[k]][c];
  }
  return p;
}

std::vector<std::uint32_t> Topology::fanWalk(std::uint32_t v, std::uint32_t from,
                                             std::uint32_t keep, std::uint32_t to) const {
  std::vector<std::uint32_t> out;
  std::uint32_t cur = from, shared = keep;
  const std::size_t limit = facesAround(v).size() + 1;
  while (out.size() <= limit) {
    const Triangle& t = mesh.faces[cur];
    const int cv = cornerOf(cur, v);
    if (cv < 0) return {};
    // The third vertex x of cur (neither v nor `shared`): cross edge (v, x),
    // the edge opposite the corner of `shared`.
    int cs = -1;
    for (int k = 0; k < 3; ++k) {
      if (t[k] == shared) cs = k;
    }
    if (cs < 0) return {};
    const int cx = 3 - cv - cs;
    const std::uint32_t next = opposite[cur][cs];
    if (next == kNone) return {};
    out.push_back(next);
    if (next == to) return out;
    shared = t[cx];
    cur = next;
  }
  return {};
}

}  // namespace heatgeo::core::path
