#include "heatgeo/intrinsic.h"

#include <algorithm>
#include <cmath>
#include <deque>

namespace heatgeo::core {
namespace {

// Halfedges of face f occupy slots 3f, 3f+1, 3f+2 in cyclic order; slot
// 3f+k runs from corner k to corner k+1 of the face.
struct Halfedges {
  std::vector<std::uint32_t> tail;
  std::vector<std::int64_t> twin;  // -1: boundary or not flippable
  std::vector<double> length;

  static std::size_t next(std::size_t h) { return h - h % 3 + (h % 3 + 1) % 3; }
  std::uint32_t head(std::size_t h) const { return tail[next(h)]; }
};

Halfedges build(const std::vector<Triangle>& faces, const EdgeLengths& lengths) {
  Halfedges he;
  const std::size_t nh = faces.size() * 3;
  he.tail.resize(nh);
  he.twin.assign(nh, -1);
  he.length.resize(nh);
  struct Key {
    std::uint32_t a, b;
    std::uint32_t h;
  };
  // Halfedges grouped by their smaller endpoint (a counting sort: linear,
  // where one std::sort of all keys was most of the flips' own time), then
  // each vertex's few keys sorted in place.
  std::uint32_t nv = 0;
  for (const Triangle& t : faces) nv = std::max({nv, t[0] + 1, t[1] + 1, t[2] + 1});
  std::vector<std::uint32_t> start(std::size_t{nv} + 1, 0);
  for (std::size_t f = 0; f < faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const std::size_t h = 3 * f + k;
      he.tail[h] = faces[f][k];
      he.length[h] = lengths.lengths[f][(k + 2) % 3];
      ++start[std::min(faces[f][k], faces[f][(k + 1) % 3]) + std::size_t{1}];
    }
  }
  for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<Key> keys(nh);
  {
    std::vector<std::uint32_t> next(start.begin(), start.end() - 1);
    for (std::size_t f = 0; f < faces.size(); ++f) {
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t a = faces[f][k], b = faces[f][(k + 1) % 3];
        keys[next[std::min(a, b)]++] = {std::min(a, b), std::max(a, b),
                                        static_cast<std::uint32_t>(3 * f + k)};
      }
    }
  }
  const auto by_key = [](const Key& x, const Key& y) {
    return x.b != y.b ? x.b < y.b : x.h < y.h;  // within one bucket a is equal
  };
  for (std::size_t v = 0; v < nv; ++v) {
    std::sort(keys.begin() + start[v], keys.begin() + start[v + 1], by_key);
  }
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i + 1;
    while (j < keys.size() && keys[j].a == keys[i].a && keys[j].b == keys[i].b) ++j;
    // Exactly two opposite halfedges: a manifold, consistently oriented edge.
    if (j - i == 2 && he.tail[keys[i].h] != he.tail[keys[i + 1].h]) {
      he.twin[keys[i].h] = keys[i + 1].h;
      he.twin[keys[i + 1].h] = keys[i].h;
    }
    i = j;
  }
  return he;
}

// Cotangent of the angle opposite halfedge h in its face.
double cotOpposite(const Halfedges& he, std::size_t h) {
  const std::size_t h1 = Halfedges::next(h), h2 = Halfedges::next(h1);
  const double c = he.length[h], a = he.length[h1], b = he.length[h2];
  const double area = triangleArea(a, b, c);
  if (!(area > 0)) return 0.0;
  return (a * a + b * b - c * c) / (4.0 * area);
}

constexpr double kDelaunayTolerance = 1e-12;

}  // namespace

IntrinsicTriangulation intrinsicDelaunay(const Mesh& mesh, const EdgeLengths& lengths) {
  Halfedges he = build(mesh.faces, lengths);
  const std::size_t nh = he.tail.size();
  std::deque<std::size_t> queue;
  std::vector<char> queued(nh, 0);
  for (std::size_t h = 0; h < nh; ++h) {
    if (he.twin[h] >= 0 && static_cast<std::size_t>(he.twin[h]) > h) {
      queue.push_back(h);
      queued[h] = 1;
    }
  }
  const std::size_t edges = nh / 2 + 1;
  const std::size_t max_flips = 50 * edges + 1000;
  IntrinsicTriangulation out;
  auto push = [&](std::size_t h) {
    if (he.twin[h] < 0) return;
    const std::size_t e = std::min(h, static_cast<std::size_t>(he.twin[h]));
    if (!queued[e]) {
      queued[e] = 1;
      queue.push_back(e);
    }
  };
  while (!queue.empty() && out.flips < max_flips) {
    const std::size_t h = queue.front();
    queue.pop_front();
    queued[h] = 0;
    if (he.twin[h] < 0) continue;
    const auto t = static_cast<std::size_t>(he.twin[h]);
    if (cotOpposite(he, h) + cotOpposite(he, t) >= -kDelaunayTolerance) continue;

    // Face A = (i, j, k) with h: i→j; face B = (j, i, l) with t: j→i.
    const std::size_t h1 = Halfedges::next(h), h2 = Halfedges::next(h1);
    const std::size_t t1 = Halfedges::next(t), t2 = Halfedges::next(t1);
    const std::uint32_t i = he.tail[h], j = he.tail[t], k = he.tail[h2], l = he.tail[t2];
    if (k == l) continue;  // the new edge would be a loop: refuse
    // Lay the two triangles out in the plane and measure the diagonal kl.
    const double c = he.length[h];
    const double a = he.length[h1], b = he.length[h2];  // |jk|, |ki|
    const double d = he.length[t1], e = he.length[t2];  // |il|, |lj|
    const double xk = (c * c + b * b - a * a) / (2 * c);
    const double yk = std::sqrt(std::max(0.0, b * b - xk * xk));
    const double xl = (c * c + d * d - e * e) / (2 * c);
    const double yl = -std::sqrt(std::max(0.0, d * d - xl * xl));
    const double kl = std::hypot(xk - xl, yk - yl);
    if (!(kl > 0) || !std::isfinite(kl)) continue;

    struct Slot {
      std::uint32_t tail;
      std::int64_t twin;
      double length;
    };
    const Slot s_h2{he.tail[h2], he.twin[h2], he.length[h2]};  // k→i
    const Slot s_t1{he.tail[t1], he.twin[t1], he.length[t1]};  // i→l
    const Slot s_t2{he.tail[t2], he.twin[t2], he.length[t2]};  // l→j
    const Slot s_h1{he.tail[h1], he.twin[h1], he.length[h1]};  // j→k
    const std::size_t fa = h - h % 3, fb = t - t % 3;
    auto put = [&](std::size_t slot, const Slot& s) {
      he.tail[slot] = s.tail;
      he.twin[slot] = s.twin;
      he.length[slot] = s.length;
      if (s.twin >= 0) he.twin[static_cast<std::size_t>(s.twin)] = static_cast<std::int64_t>(slot);
    };
    // A' = (k, i, l): k→i, i→l, l→k.   B' = (l, j, k): l→j, j→k, k→l.
    put(fa + 0, s_h2);
    put(fa + 1, s_t1);
    put(fb + 0, s_t2);
    put(fb + 1, s_h1);
    he.tail[fa + 2] = l;
    he.tail[fb + 2] = k;
    he.length[fa + 2] = he.length[fb + 2] = kl;
    he.twin[fa + 2] = static_cast<std::int64_t>(fb + 2);
    he.twin[fb + 2] = static_cast<std::int64_t>(fa + 2);
    // The queue holds edges by their smaller slot; slots moved, so requeue
    // the four outer edges by their new places.
    for (std::size_t slot : {fa + 0, fa + 1, fb + 0, fb + 1}) push(slot);
    ++out.flips;
    (void)i;
    (void)j;
  }

  const std::size_t nf = mesh.faces.size();
  out.faces.resize(nf);
  out.lengths.lengths.resize(nf);
  out.lengths.mean_edge_length = lengths.mean_edge_length;
  out.lengths.mollify_delta = lengths.mollify_delta;
  for (std::size_t f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      out.faces[f][k] = he.tail[3 * f + k];
      out.lengths.lengths[f][(k + 2) % 3] = he.length[3 * f + k];
    }
  }
  for (std::size_t h = 0; h < nh; ++h) {
    if (he.twin[h] >= 0 && static_cast<std::size_t>(he.twin[h]) > h &&
        cotOpposite(he, h) + cotOpposite(he, static_cast<std::size_t>(he.twin[h])) <
            -kDelaunayTolerance) {
      ++out.non_delaunay_edges;
    }
  }
  return out;
}

std::vector<double> interiorCotanSums(const std::vector<Triangle>& faces,
                                      const EdgeLengths& lengths) {
  const Halfedges he = build(faces, lengths);
  std::vector<double> sums;
  for (std::size_t h = 0; h < he.tail.size(); ++h) {
    if (he.twin[h] >= 0 && static_cast<std::size_t>(he.twin[h]) > h) {
      sums.push_back(cotOpposite(he, h) + cotOpposite(he, static_cast<std::size_t>(he.twin[h])));
    }
  }
  return sums;
}

}  // namespace heatgeo::core
