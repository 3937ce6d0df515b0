// Steps (2) and (3) of a geodesic path (geodesic_path.h): the shortest path
// through an unfolded face strip (the funnel algorithm), and the rerouting of
// the strip around vertices where that path is not locally shortest.
#include <algorithm>
#include <numbers>
#include <unordered_map>

#include "path/path_internal.h"
#include "tuning.h"

namespace heatgeo::core::path {

namespace {

struct V2 {
  double x = 0, y = 0;
};
V2 operator-(V2 a, V2 b) {
  return {a.x - b.x, a.y - b.y};
}
double cross2(V2 a, V2 b) {
  return a.x * b.y - a.y * b.x;
}
double angle2(V2 a, V2 b) {
  return std::atan2(std::abs(cross2(a, b)), a.x * b.x + a.y * b.y);
}

// A point of the unfolded strip: a mesh vertex (or kStart/kEnd) at a place.
constexpr std::uint32_t kStart = kNone - 1, kEnd = kNone - 2;
struct Node {
  V2 p;
  std::uint32_t id = kNone;
};
bool same(const Node& a, const Node& b) {
  return a.id == b.id && a.p.x == b.p.x && a.p.y == b.p.y;
}

struct Portal {
  Node left, right;
};

// A bend of the funnel path: the node and the index of its portal (0 the
// start, n + 1 the end, i + 1 the strip's edge i between faces i and i + 1).
struct Corner {
  Node node;
  std::size_t portal = 0;
};

struct Unfolded {
  std::vector<std::array<V2, 3>> pos;  // per strip face, per corner
  std::vector<Portal> portals;         // start, the strip's edges, end
};

double length3(const Mesh& m, std::uint32_t a, std::uint32_t b) {
  return norm(sub(m.vertices[a], m.vertices[b]));
}

Unfolded unfold(const Topology& topo, const std::vector<std::uint32_t>& strip,
                const Endpoint& source, const Endpoint& target) {
  const Mesh& m = topo.mesh;
  Unfolded u;
  u.pos.resize(strip.size());
  {
    const Triangle& t = m.faces[strip[0]];
    const double l01 = length3(m, t[0], t[1]), l02 = length3(m, t[0], t[2]);
    const double l12 = length3(m, t[1], t[2]);
    const double x = l01 > 0 ? (l02 * l02 - l12 * l12 + l01 * l01) / (2 * l01) : 0;
    u.pos[0] = {V2{0, 0}, V2{l01, 0}, V2{x, std::sqrt(std::max(0.0, l02 * l02 - x * x))}};
  }
  auto at = [&](const std::array<double, 3>& b, std::size_t i) {
    V2 p;
    for (int k = 0; k < 3; ++k) {
      p.x += b[k] * u.pos[i][k].x;
      p.y += b[k] * u.pos[i][k].y;
    }
    return p;
  };
  u.portals.push_back({Node{at(source.bary, 0), source.vertex != kNone ? source.vertex : kStart},
                       Node{at(source.bary, 0), source.vertex != kNone ? source.vertex : kStart}});
  for (std::size_t i = 0; i + 1 < strip.size(); ++i) {
    const Triangle& f = m.faces[strip[i]];
    const Triangle& g = m.faces[strip[i + 1]];
    int ic = 0;
    while (ic < 3 && topo.cornerOf(strip[i + 1], f[ic]) >= 0) ++ic;
    const int ia = (ic + 1) % 3, ib = (ic + 2) % 3;
    const int ga = topo.cornerOf(strip[i + 1], f[ia]), gb = topo.cornerOf(strip[i + 1], f[ib]);
    const int gd = 3 - ga - gb;
    const V2 a = u.pos[i][ia], b = u.pos[i][ib], c = u.pos[i][ic];
    const double lab = std::sqrt((b.x - a.x) * (b.x - a.x) + (b.y - a.y) * (b.y - a.y));
    const double la = length3(m, g[gd], f[ia]), lb = length3(m, g[gd], f[ib]);
    V2 d = a;
    if (lab > 0) {
      const V2 e{(b.x - a.x) / lab, (b.y - a.y) / lab};
      const double x = (la * la - lb * lb + lab * lab) / (2 * lab);
      const double y = std::sqrt(std::max(0.0, la * la - x * x));
      const double side = cross2(b - a, c - a) > 0 ? -1.0 : 1.0;  // away from c
      d = {a.x + x * e.x - side * y * e.y, a.y + x * e.y + side * y * e.x};
    }
    u.pos[i + 1][ga] = a;
    u.pos[i + 1][gb] = b;
    u.pos[i + 1][gd] = d;
    const Node na{a, f[ia]}, nb{b, f[ib]};
    // Seen from c, crossing the edge: b is on the left when a, b turn counterclockwise.
    if (cross2(a - c, b - c) > 0) {
      u.portals.push_back({nb, na});
    } else {
      u.portals.push_back({na, nb});
    }
  }
  const Node end{at(target.bary, strip.size() - 1), target.vertex != kNone ? target.vertex : kEnd};
  u.portals.push_back({end, end});
  return u;
}

// The shortest path through the portals: the "simple stupid funnel"
// (Mononen 2010) of Lee & Preparata's funnel algorithm, with the apex's
// degenerate sides told by node identity rather than by coordinates.
std::vector<Corner> funnel(const std::vector<Portal>& portals) {
  std::vector<Corner> corners{{portals[0].left, 0}};
  Node apex = portals[0].left, left = apex, right = apex;
  std::size_t apex_i = 0, left_i = 0, right_i = 0;
  auto push = [&](const Node& n, std::size_t i) {
    if (!same(corners.back().node, n)) corners.push_back({n, i});
  };
  for (std::size_t i = 1; i < portals.size(); ++i) {
    const Node& l = portals[i].left;
    const Node& r = portals[i].right;
    if (cross2(right.p - apex.p, r.p - apex.p) >= 0) {  // r narrows the right side
      if (same(apex, right) || cross2(left.p - apex.p, r.p - apex.p) < 0) {
        right = r;
        right_i = i;
      } else {  // r crosses the left side: its node bends the path
        push(left, left_i);
        apex = left;
        apex_i = left_i;
        right = apex;
        right_i = apex_i;
        i = apex_i;
        continue;
      }
    }
    if (cross2(left.p - apex.p, l.p - apex.p) <= 0) {  // l narrows the left side
      if (same(apex, left) || cross2(right.p - apex.p, l.p - apex.p) > 0) {
        left = l;
        left_i = i;
      } else {
        push(right, right_i);
        apex = right;
        apex_i = right_i;
        left = apex;
        left_i = apex_i;
        i = apex_i;
        continue;
      }
    }
  }
  if (same(corners.back().node, portals.back().left)) {
    corners.back().portal = portals.size() - 1;
  } else {
    corners.push_back({portals.back().left, portals.size() - 1});
  }
  return corners;
}

// A strip run [a, b] of faces around the bend `k`, and the angle the path
// makes on the strip's side of it.
struct Bend {
  std::size_t a = 0, b = 0;
  std::uint32_t vertex = kNone, keep = kNone;
  double other_side = 0;  // the vertex's angle left on the other side
};

Bend bendAt(const Topology& topo, const std::vector<std::uint32_t>& strip, const Unfolded& u,
            const std::vector<Corner>& corners, std::size_t k) {
  Bend bend;
  const std::uint32_t v = corners[k].node.id;
  bend.vertex = v;
  std::size_t a = corners[k].portal - 1, b = a + 1;
  while (a > 0 && topo.cornerOf(strip[a - 1], v) >= 0) --a;
  while (b + 1 < strip.size() && topo.cornerOf(strip[b + 1], v) >= 0) ++b;
  bend.a = a;
  bend.b = b;
  auto other = [&](const Portal& p) { return p.left.id == v ? p.right : p.left; };
  const V2 pv = corners[k].node.p;
  const Node in = other(u.portals[a + 1]), out = other(u.portals[b]);
  bend.keep = in.id;
  double alpha = angle2(corners[k - 1].node.p - pv, in.p - pv) +
                 angle2(corners[k + 1].node.p - pv, out.p - pv);
  for (std::size_t i = a + 1; i < b; ++i) {
    alpha += topo.corner_angle[strip[i]][topo.cornerOf(strip[i], v)];
  }
  bend.other_side = topo.angle_sum[v] - alpha;
  return bend;
}

// Cuts out every loop (a face met twice) and, for an end on a vertex, the
// faces beyond the last (source side) or first (target side) face holding it.
void tidy(const Topology& topo, std::vector<std::uint32_t>& strip, const Endpoint& source,
          const Endpoint& target) {
  std::vector<std::uint32_t> sorted = strip;
  std::sort(sorted.begin(), sorted.end());
  const bool loops = std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end();
  std::vector<std::uint32_t> out;
  std::unordered_map<std::uint32_t, std::size_t> where;
  if (!loops) out = strip;
  for (std::uint32_t f : loops ? strip : std::vector<std::uint32_t>{}) {
    const auto it = where.find(f);
    if (it != where.end()) {
      while (out.size() > it->second + 1) {
        where.erase(out.back());
        out.pop_back();
      }
      continue;
    }
    where[f] = out.size();
    out.push_back(f);
  }
  if (source.vertex != kNone) {
    std::size_t last = 0;
    for (std::size_t i = 0; i < out.size(); ++i) {
      if (topo.cornerOf(out[i], source.vertex) >= 0) last = i;
    }
    out.erase(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(last));
  }
  if (target.vertex != kNone) {
    std::size_t first = out.size() - 1;
    for (std::size_t i = out.size(); i-- > 0;) {
      if (topo.cornerOf(out[i], target.vertex) >= 0) first = i;
    }
    out.resize(first + 1);
  }
  strip = std::move(out);
}

// The end `e` on face f (a vertex end takes its corner there).
Endpoint onFace(const Topology& topo, const Endpoint& e, std::uint32_t f) {
  if (e.vertex == kNone) return e;
  Endpoint out = e;
  out.face = f;
  out.bary = {0, 0, 0};
  out.bary[static_cast<std::size_t>(topo.cornerOf(f, e.vertex))] = 1;
  return out;
}

PathPoint vertexPoint(const Topology& topo, std::uint32_t f, std::uint32_t v) {
  PathPoint p;
  p.point.face = f;
  p.point.bary = {0, 0, 0};
  p.point.bary[static_cast<std::size_t>(topo.cornerOf(f, v))] = 1;
  p.xyz = topo.mesh.vertices[v];
  return p;
}

// The surface points of the funnel path: the source, where it crosses each
// strip edge (a vertex where it bends or touches one), the target.
GeodesicPath assemble(const Topology& topo, const std::vector<std::uint32_t>& strip,
                      const Unfolded& u, const std::vector<Corner>& corners, const Endpoint& source,
                      const Endpoint& target) {
  std::vector<PathPoint> pts;
  pts.push_back({SurfacePoint{source.face, source.bary}, topo.position(source.face, source.bary)});
  for (std::size_t k = 0; k + 1 < corners.size(); ++k) {
    const Node& p = corners[k].node;
    const Node& q = corners[k + 1].node;
    for (std::size_t i = corners[k].portal + 1; i <= corners[k + 1].portal; ++i) {
      if (i + 1 == u.portals.size()) {
        pts.push_back(
            {SurfacePoint{target.face, target.bary}, topo.position(target.face, target.bary)});
        continue;
      }
      const Portal& portal = u.portals[i];
      const std::uint32_t f = strip[i - 1];
      const Node* hit = nullptr;
      for (const Node* n : {&portal.left, &portal.right}) {
        if (same(*n, p) || same(*n, q)) hit = n;
      }
      if (hit == nullptr) {
        const V2 e = portal.right.p - portal.left.p, d = q.p - p.p;
        const double den = cross2(e, d);
        double t = den != 0 ? cross2(p.p - portal.left.p, d) / den : 0.5;
        t = std::clamp(t, 0.0, 1.0);
        if (t < 1e-12) hit = &portal.left;
        if (t > 1 - 1e-12) hit = &portal.right;
        if (hit == nullptr) {
          PathPoint pp;
          pp.point.face = f;
          pp.point.bary = {0, 0, 0};
          pp.point.bary[static_cast<std::size_t>(topo.cornerOf(f, portal.left.id))] = 1 - t;
          pp.point.bary[static_cast<std::size_t>(topo.cornerOf(f, portal.right.id))] = t;
          pp.xyz = topo.position(f, pp.point.bary);
          pts.push_back(pp);
          continue;
        }
      }
      pts.push_back(vertexPoint(topo, f, hit->id));
    }
  }
  GeodesicPath out;
  for (const PathPoint& p : pts) {
    if (!out.points.empty()) {
      const double step = norm(sub(p.xyz, out.points.back().xyz));
      if (step <= 1e-14 * (1 + norm(p.xyz))) continue;  // the same point again
      out.length += step;
    }
    out.points.push_back(p);
  }
  return out;
}

}  // namespace

namespace {

struct Relaxed {
  Endpoint source, target;
  Unfolded u;
  std::vector<Corner> corners;
};

// Reroutes `strip` around every bend whose vertex leaves less than π on the
// other side until none is left: a locally shortest path.
Relaxed relax(const Topology& topo, std::vector<std::uint32_t>& strip, const Endpoint& source_in,
              const Endpoint& target_in) {
  for (std::size_t round = 0;; ++round) {
    tidy(topo, strip, source_in, target_in);
    Relaxed r;
    r.source = onFace(topo, source_in, strip.front());
    r.target = onFace(topo, target_in, strip.back());
    r.u = unfold(topo, strip, r.source, r.target);
    r.corners = funnel(r.u.portals);
    bool changed = false;
    if (round < tuning::kPathMaxReroutes) {
      // From the end backwards, so that a reroute leaves earlier indices be;
      // runs that overlap one already rerouted wait for the next round.
      std::size_t limit = strip.size();
      for (std::size_t k = r.corners.size() - 1; k-- > 1;) {
        const Bend bend = bendAt(topo, strip, r.u, r.corners, k);
        if (bend.b > limit || topo.open_fan[bend.vertex] ||
            !(bend.other_side < std::numbers::pi - tuning::kPathAngleSlack)) {
          continue;
        }
        std::vector<std::uint32_t> fan =
            topo.fanWalk(bend.vertex, strip[bend.a], bend.keep, strip[bend.b]);
        if (fan.empty()) continue;
        strip.erase(strip.begin() + static_cast<std::ptrdiff_t>(bend.a + 1),
                    strip.begin() + static_cast<std::ptrdiff_t>(bend.b + 1));
        strip.insert(strip.begin() + static_cast<std::ptrdiff_t>(bend.a + 1), fan.begin(),
                     fan.end());
        limit = bend.a;
        changed = true;
      }
    }
    if (!changed) return r;
  }
}

}  // namespace

GeodesicPath straighten(const Topology& topo, std::vector<std::uint32_t>& strip,
                        const Endpoint& source, const Endpoint& target) {
  const Relaxed r = relax(topo, strip, source, target);
  return assemble(topo, strip, r.u, r.corners, r.source, r.target);
}

}  // namespace heatgeo::core::path
