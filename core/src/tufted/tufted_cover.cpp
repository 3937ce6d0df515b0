#include <algorithm>
#include <cmath>
#include <numeric>

#include "heatgeo/tufted.h"

namespace heatgeo::core {
namespace {

// The angle of point c about the axis a → b (a unit frame perpendicular to
// the axis, fixed per edge): the faces' cyclic order about their edge.
struct EdgeFrame {
  Vec3 origin, u, w;

  EdgeFrame(const Vec3& a, const Vec3& b) : origin(a) {
    Vec3 e{b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double len = std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
    if (len > 0) {
      for (double& x : e) x /= len;
    } else {
      e = {1, 0, 0};
    }
    // u: the unit axis least aligned with e, made perpendicular to it.
    int m = 0;
    for (int k = 1; k < 3; ++k) {
      if (std::abs(e[k]) < std::abs(e[m])) m = k;
    }
    Vec3 axis{0, 0, 0};
    axis[m] = 1;
    const double d = axis[0] * e[0] + axis[1] * e[1] + axis[2] * e[2];
    u = {axis[0] - d * e[0], axis[1] - d * e[1], axis[2] - d * e[2]};
    const double ul = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    for (double& x : u) x /= ul;
    w = {e[1] * u[2] - e[2] * u[1], e[2] * u[0] - e[0] * u[2], e[0] * u[1] - e[1] * u[0]};
  }

  double angle(const Vec3& c) const {
    const Vec3 d{c[0] - origin[0], c[1] - origin[1], c[2] - origin[2]};
    return std::atan2(d[0] * w[0] + d[1] * w[1] + d[2] * w[2],
                      d[0] * u[0] + d[1] * u[1] + d[2] * u[2]);
  }
};

}  // namespace

TuftedCover tuftedCover(const Mesh& mesh, const EdgeLengths& lengths,
                        const SortedHalfedges* sorted) {
  const std::size_t nf = mesh.faces.size();
  TuftedCover cover;
  cover.faces.resize(2 * nf);
  cover.lengths.lengths.resize(2 * nf);
  cover.lengths.mean_edge_length = lengths.mean_edge_length;
  cover.lengths.mollify_delta = lengths.mollify_delta;
  for (std::size_t f = 0; f < nf; ++f) {
    const Triangle& t = mesh.faces[f];
    const auto& l = lengths.lengths[f];
    cover.faces[2 * f] = t;
    cover.faces[2 * f + 1] = {t[0], t[2], t[1]};
    cover.lengths.lengths[2 * f] = l;
    cover.lengths.lengths[2 * f + 1] = {l[0], l[2], l[1]};
  }
  cover.twins.assign(6 * nf, -1);

  SortedHalfedges own;
  if (sorted == nullptr) {
    own = sortedHalfedges(mesh.faces);
    sorted = &own;
  }
  // Input side k of face f (corner k → k + 1) is cover halfedge 3·2f + k on
  // the front and, reversed, 3(2f + 1) + (2 - k) on the back.
  auto front = [](std::size_t slot) {
    return static_cast<std::int64_t>(3 * (2 * (slot / 3)) + slot % 3);
  };
  auto back = [](std::size_t slot) {
    return static_cast<std::int64_t>(3 * (2 * (slot / 3) + 1) + (2 - slot % 3));
  };
  const std::vector<std::uint64_t>& keys = sorted->keys;
  const std::vector<std::uint32_t>& slots = sorted->slots;
  std::vector<std::pair<double, std::uint32_t>> around;
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i + 1;
    while (j < keys.size() && keys[j] == keys[i]) ++j;
    const auto a = static_cast<std::uint32_t>(keys[i] >> 32);
    const auto b = static_cast<std::uint32_t>(keys[i] & 0xffffffffu);
    around.clear();
    if (j - i == 1) {
      around.emplace_back(0.0, slots[i]);
    } else {
      const EdgeFrame frame(mesh.vertices[a], mesh.vertices[b]);
      for (std::size_t s = i; s < j; ++s) {
        const std::uint32_t slot = slots[s];
        const std::uint32_t apex = mesh.faces[slot / 3][(slot % 3 + 2) % 3];
        around.emplace_back(frame.angle(mesh.vertices[apex]), slot);
      }
      std::stable_sort(around.begin(), around.end(),
                       [](const auto& x, const auto& y) { return x.first < y.first; });
    }
    // A face's copy running a → b faces the next face about the edge (its
    // normal is e × (apex - a), the direction of increasing angle); it is
    // glued to the next face's copy running b → a.
    for (std::size_t p = 0; p < around.size(); ++p) {
      const std::uint32_t s = around[p].second;
      const std::uint32_t t = around[(p + 1) % around.size()].second;
      const bool s_forward = mesh.faces[s / 3][s % 3] == a;  // front runs a → b
      const bool t_forward = mesh.faces[t / 3][t % 3] == a;
      const std::int64_t up = s_forward ? front(s) : back(s);
      const std::int64_t down = t_forward ? back(t) : front(t);
      cover.twins[static_cast<std::size_t>(up)] = down;
      cover.twins[static_cast<std::size_t>(down)] = up;
    }
    i = j;
  }
  return cover;
}

IntrinsicTriangulation tuftedDelaunay(const Mesh& mesh, const EdgeLengths& lengths,
                                      const SortedHalfedges* sorted, bool allow_loops,
                                      const RefineOptions* refine) {
  const TuftedCover cover = tuftedCover(mesh, lengths, sorted);
  return intrinsicDelaunayGlued(cover.faces, cover.lengths, cover.twins, mesh.vertices.size(),
                                allow_loops, refine);
}

TuftedOperators tuftedLaplacian(const Mesh& mesh) {
  validateMesh(mesh);
  const EdgeLengths lengths = edgeLengths(mesh);
  IntrinsicTriangulation idt = tuftedDelaunay(mesh, lengths);
  Mesh cover;
  cover.vertices = mesh.vertices;
  cover.faces = std::move(idt.faces);
  TuftedOperators out;
  out.laplacian = 0.5 * cotanLaplacian(cover, idt.lengths);
  out.mass = 0.5 * lumpedMass(cover, idt.lengths);
  out.flips = idt.flips;
  return out;
}

bool needsTufted(const Mesh& mesh, const SortedHalfedges& sorted) {
  const std::vector<std::uint64_t>& keys = sorted.keys;
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i + 1;
    while (j < keys.size() && keys[j] == keys[i]) ++j;
    if (j - i > 2) return true;
    if (j - i == 2) {
      const std::uint32_t s = sorted.slots[i], t = sorted.slots[i + 1];
      if (mesh.faces[s / 3][s % 3] == mesh.faces[t / 3][t % 3]) return true;
    }
    i = j;
  }
  return false;
}

}  // namespace heatgeo::core
