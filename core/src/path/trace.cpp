// Step (1) of a geodesic path (geodesic_path.h): the strip of faces crossed
// by steepest descent of the distance field from the target to the source.
// Inside a face the field is linear, so the descent is a straight line along
// -∇φ; where the flows of two faces meet on an edge (a valley) it follows the
// edge to its lower end; at a vertex it leaves into the face or along the
// edge of steepest descent. The trace only has to find the right faces: the
// exact line is recomputed by the funnel (strip.cpp). Where it stalls (a
// local minimum of the heat method's field, a degenerate face), the strip is
// a shortest path in the face-adjacency graph instead.
#include <algorithm>
#include <functional>
#include <limits>
#include <queue>
#include <unordered_set>

#include "path/path_internal.h"

namespace heatgeo::core::path {

namespace {

// The descent in a face: d(bary)/ds along d = -∇φ (|d| = |∇φ|).
struct Flow {
  std::array<double, 3> db{0, 0, 0};
  double slope = 0;
  bool ok = false;
};

Flow faceFlow(const Topology& topo, std::span<const double> field, std::uint32_t f) {
  const Triangle& t = topo.mesh.faces[f];
  const Vec3& p0 = topo.mesh.vertices[t[0]];
  const Vec3& p1 = topo.mesh.vertices[t[1]];
  const Vec3& p2 = topo.mesh.vertices[t[2]];
  const Vec3 n2 = cross(sub(p1, p0), sub(p2, p0));
  const double a2 = norm(n2);
  const double scale = dot(sub(p1, p0), sub(p1, p0)) + dot(sub(p2, p0), sub(p2, p0));
  Flow out;
  if (!(a2 > 1e-14 * scale)) return out;  // degenerate: no gradient
  const Vec3 n{n2[0] / a2, n2[1] / a2, n2[2] / a2};
  const std::array<const Vec3*, 3> p{&p0, &p1, &p2};
  std::array<Vec3, 3> gb;
  Vec3 g{0, 0, 0};
  for (int i = 0; i < 3; ++i) {
    const Vec3 e = cross(n, sub(*p[(i + 2) % 3], *p[(i + 1) % 3]));
    gb[i] = {e[0] / a2, e[1] / a2, e[2] / a2};
    for (int c = 0; c < 3; ++c) g[c] += field[t[i]] * gb[i][c];
  }
  out.slope = norm(g);
  if (!(out.slope > 0) || !std::isfinite(out.slope)) return out;
  for (int i = 0; i < 3; ++i) out.db[i] = -dot(gb[i], g);
  out.ok = true;
  return out;
}

class Tracer {
 public:
  Tracer(const Topology& topo, std::span<const double> field, const Endpoint& source)
      : topo_(topo), field_(field), source_(source) {}

  // True with strip_ filled (target's face first), false where it stalls.
  // With a `lead` (a chain of mesh edges from the target's face, as in
  // follow) the descent starts at its last vertex instead of the target.
  bool run(const Endpoint& target, std::span<const std::uint32_t> lead = {}) {
    std::uint32_t face = target.face, vertex = target.vertex, from = kNone;
    std::array<double, 3> b = target.bary;
    if (!lead.empty()) {
      if (!walk(target, lead, from)) return false;
      vertex = lead.back();
    }
    const std::size_t limit = 4 * topo_.mesh.faces.size() + 64;
    for (std::size_t step = 0; step < limit; ++step) {
      if (vertex == kNone) {
        if (strip_.empty() || strip_.back() != face) strip_.push_back(face);
        if (sourceFace(face)) return true;
        if (!faceStep(face, b, vertex, from)) return false;
      } else {
        if (sourceVertex(vertex)) return finish(vertex, from);
        if (!visited_.insert(vertex).second) return false;
        if (!vertexStep(vertex, from, face, b)) return false;
      }
    }
    return false;
  }

  // The strip along a chain of mesh edges: `chain` from a vertex of the
  // target's face (or the target vertex) to the source's vertex or a vertex
  // of its face.
  bool follow(const Endpoint& target, const std::vector<std::uint32_t>& chain) {
    std::uint32_t from = kNone;
    return walk(target, chain, from) && finish(chain.back(), from);
  }

  std::vector<std::uint32_t> strip_;

 private:
  bool walk(const Endpoint& target, std::span<const std::uint32_t> chain, std::uint32_t& from) {
    if (target.vertex == kNone) {
      strip_.push_back(target.face);
      from = target.face;
    }
    for (std::size_t i = 0; i + 1 < chain.size(); ++i) {
      std::uint32_t g = kNone;
      for (std::uint32_t f : topo_.facesAround(chain[i])) {
        if (topo_.cornerOf(f, chain[i + 1]) >= 0) {
          g = f;
          if (f == from) break;
        }
      }
      if (g == kNone || !connect(chain[i], from, g)) return false;
      from = g;
    }
    return true;
  }

  bool sourceFace(std::uint32_t f) const {
    return source_.vertex != kNone ? topo_.cornerOf(f, source_.vertex) >= 0 : f == source_.face;
  }
  bool sourceVertex(std::uint32_t v) const {
    return source_.vertex != kNone ? v == source_.vertex : topo_.cornerOf(source_.face, v) >= 0;
  }

  bool finish(std::uint32_t v, std::uint32_t from) {
    if (source_.vertex != kNone) {
      if (from == kNone) strip_.push_back(source_.face);
      return true;
    }
    return connect(v, from, source_.face);
  }

  // Appends the faces around v from `from` to `to`, the way of smaller angle.
  bool connect(std::uint32_t v, std::uint32_t from, std::uint32_t to) {
    if (from == kNone) {
      if (strip_.empty() || strip_.back() != to) strip_.push_back(to);
      return true;
    }
    if (from == to) return true;
    const Triangle& t = topo_.mesh.faces[from];
    std::vector<std::uint32_t> best;
    double best_angle = std::numeric_limits<double>::infinity();
    for (std::uint32_t keep : t) {
      if (keep == v) continue;
      std::vector<std::uint32_t> fan = topo_.fanWalk(v, from, keep, to);
      if (fan.empty()) continue;
      double angle = 0;
      for (std::uint32_t f : fan) angle += topo_.corner_angle[f][topo_.cornerOf(f, v)];
      if (angle < best_angle) {
        best_angle = angle;
        best = std::move(fan);
      }
    }
    if (best.empty()) return false;
    strip_.insert(strip_.end(), best.begin(), best.end());
    return true;
  }

  // Moves across face f from b along the descent: to the next face, or to a
  // vertex (`vertex`, entered from `from`).
  bool faceStep(std::uint32_t& f, std::array<double, 3>& b, std::uint32_t& vertex,
                std::uint32_t& from) {
    const Triangle& t = topo_.mesh.faces[f];
    const Flow fl = faceFlow(topo_, field_, f);
    const double tiny = 1e-12 * (std::abs(fl.db[0]) + std::abs(fl.db[1]) + std::abs(fl.db[2]));
    int exit = -1;
    double s = std::numeric_limits<double>::infinity();
    if (fl.ok) {
      for (int i = 0; i < 3; ++i) {
        if (fl.db[i] < -tiny && b[i] / -fl.db[i] < s) {
          s = b[i] / -fl.db[i];
          exit = i;
        }
      }
    }
    if (exit < 0) {  // no descent: on to the lowest corner
      int low = 0;
      for (int k = 1; k < 3; ++k) {
        if (field_[t[k]] < field_[t[low]]) low = k;
      }
      vertex = t[low];
      from = f;
      return true;
    }
    std::array<double, 3> nb{};
    for (int k = 0; k < 3; ++k) nb[k] = std::max(0.0, b[k] + s * fl.db[k]);
    nb[exit] = 0;
    const int j = (exit + 1) % 3, k = (exit + 2) % 3;
    const double sum = nb[j] + nb[k];
    if (!(sum > 0)) return false;
    nb[j] /= sum;
    nb[k] /= sum;
    const std::uint32_t lower = field_[t[j]] <= field_[t[k]] ? t[j] : t[k];
    if (nb[j] < 1e-12 || nb[k] < 1e-12) {  // through a corner
      vertex = nb[j] < 1e-12 ? t[k] : t[j];
      from = f;
      return true;
    }
    const std::uint32_t g = topo_.opposite[f][exit];
    if (g == kNone) {  // a boundary: along it, downhill
      vertex = lower;
      from = f;
      return true;
    }
    const int gj = topo_.cornerOf(g, t[j]), gk = topo_.cornerOf(g, t[k]);
    const int go = 3 - gj - gk;
    const Flow gl = faceFlow(topo_, field_, g);
    if (!gl.ok || !(gl.db[go] > 0)) {  // the flows meet on this edge: along it, downhill
      vertex = lower;
      from = f;
      return true;
    }
    std::array<double, 3> gb{0, 0, 0};
    gb[gj] = nb[j];
    gb[gk] = nb[k];
    f = g;
    b = gb;
    return true;
  }

  // Leaves vertex v (entered from face `from`) into the face or along the
  // edge of steepest descent; false at a local minimum.
  bool vertexStep(std::uint32_t& v, std::uint32_t& from, std::uint32_t& face,
                  std::array<double, 3>& b) {
    double best = 0;
    std::uint32_t best_face = kNone, best_vertex = kNone;
    const Vec3& pv = topo_.mesh.vertices[v];
    for (std::uint32_t g : topo_.facesAround(v)) {
      const int c = topo_.cornerOf(g, v);
      const Flow fl = faceFlow(topo_, field_, g);
      if (fl.ok && fl.db[c] < 0 && fl.db[(c + 1) % 3] >= 0 && fl.db[(c + 2) % 3] >= 0 &&
          fl.slope > best) {
        best = fl.slope;
        best_face = g;
        best_vertex = kNone;
      }
      for (int k = 1; k < 3; ++k) {
        const std::uint32_t w = topo_.mesh.faces[g][(c + k) % 3];
        const double len = norm(sub(topo_.mesh.vertices[w], pv));
        if (!(len > 0) || !(field_[w] < field_[v])) continue;
        const double slope = (field_[v] - field_[w]) / len;
        if (slope > best) {
          best = slope;
          best_face = g;
          best_vertex = w;
        }
      }
    }
    if (best_face == kNone || !connect(v, from, best_face)) return false;
    if (best_vertex != kNone) {  // along the edge (v, w): stay at a vertex
      from = best_face;
      v = best_vertex;
      return true;
    }
    face = best_face;
    b = {0, 0, 0};
    b[static_cast<std::size_t>(topo_.cornerOf(best_face, v))] = 1;
    v = kNone;
    return true;
  }

 private:
  const Topology& topo_;
  std::span<const double> field_;
  const Endpoint& source_;
  std::unordered_set<std::uint32_t> visited_;
};

// Dijkstra over faces (across manifold edges, weighted by centroid
// distance) from the target's face to the first face of the source.
std::vector<std::uint32_t> adjacencyStrip(const Topology& topo, const Endpoint& source,
                                          const Endpoint& target) {
  const std::size_t nf = topo.mesh.faces.size();
  auto centroid = [&](std::uint32_t f) { return topo.position(f, {1.0 / 3, 1.0 / 3, 1.0 / 3}); };
  auto isSource = [&](std::uint32_t f) {
    return source.vertex != kNone ? topo.cornerOf(f, source.vertex) >= 0 : f == source.face;
  };
  std::vector<double> dist(nf, std::numeric_limits<double>::infinity());
  std::vector<std::uint32_t> parent(nf, kNone);
  using Item = std::pair<double, std::uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  dist[target.face] = 0;
  queue.push({0.0, target.face});
  while (!queue.empty()) {
    const auto [d, f] = queue.top();
    queue.pop();
    if (d > dist[f]) continue;
    if (isSource(f)) {
      std::vector<std::uint32_t> strip;
      for (std::uint32_t g = f; g != kNone; g = parent[g]) strip.push_back(g);
      std::reverse(strip.begin(), strip.end());
      return strip;
    }
    const Vec3 cf = centroid(f);
    for (std::uint32_t g : topo.opposite[f]) {
      if (g == kNone) continue;
      const double nd = d + norm(sub(centroid(g), cf));
      if (nd < dist[g]) {
        dist[g] = nd;
        parent[g] = f;
        queue.push({nd, g});
      }
    }
  }
  return {};
}

}  // namespace

VertexTree edgeTree(const Topology& topo, const Endpoint& source,
                    std::span<const std::uint32_t> needed) {
  const Mesh& m = topo.mesh;
  VertexTree tree;
  tree.dist.assign(m.vertices.size(), std::numeric_limits<double>::infinity());
  tree.parent.assign(m.vertices.size(), kNone);
  std::vector<std::uint8_t> wanted(needed.empty() ? 0 : m.vertices.size(), 0);
  std::size_t waiting = 0;
  for (std::uint32_t v : needed) {
    if (!wanted[v]) ++waiting;
    wanted[v] = 1;
  }
  using Item = std::pair<double, std::uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  if (source.vertex != kNone) {
    tree.dist[source.vertex] = 0;
    queue.push({0.0, source.vertex});
  } else {
    const Vec3 p = topo.position(source.face, source.bary);
    for (std::uint32_t v : m.faces[source.face]) {
      tree.dist[v] = norm(sub(m.vertices[v], p));
      queue.push({tree.dist[v], v});
    }
  }
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > tree.dist[v]) continue;
    if (!wanted.empty() && wanted[v]) {
      wanted[v] = 0;
      if (--waiting == 0) break;  // every needed vertex settled
    }
    for (std::uint32_t f : topo.facesAround(v)) {
      for (std::uint32_t w : m.faces[f]) {
        const double nd = d + norm(sub(m.vertices[w], m.vertices[v]));
        if (nd < tree.dist[w]) {
          tree.dist[w] = nd;
          tree.parent[w] = v;
          queue.push({nd, w});
        }
      }
    }
  }
  return tree;
}

std::vector<std::uint32_t> treeStrip(const Topology& topo, const VertexTree& tree,
                                     const Endpoint& source, const Endpoint& target) {
  std::uint32_t start = target.vertex;
  if (start == kNone) {  // the corner of the target's face nearest the source along the tree
    const Vec3 p = topo.position(target.face, target.bary);
    double best = std::numeric_limits<double>::infinity();
    for (std::uint32_t v : topo.mesh.faces[target.face]) {
      const double d = tree.dist[v] + norm(sub(topo.mesh.vertices[v], p));
      if (d < best) {
        best = d;
        start = v;
      }
    }
  }
  if (start == kNone || !std::isfinite(tree.dist[start])) return {};
  std::vector<std::uint32_t> chain;
  for (std::uint32_t v = start; v != kNone; v = tree.parent[v]) chain.push_back(v);
  Tracer tracer(topo, {}, source);
  if (!tracer.follow(target, chain)) return {};
  return std::move(tracer.strip_);
}

std::vector<std::uint32_t> traceStrip(const Topology& topo, std::span<const double> field,
                                      const Endpoint& source, const Endpoint& target,
                                      std::span<const std::uint32_t> lead) {
  Tracer tracer(topo, field, source);
  if (tracer.run(target, lead)) return std::move(tracer.strip_);
  if (!lead.empty()) return {};
  return adjacencyStrip(topo, source, target);
}

}  // namespace heatgeo::core::path
