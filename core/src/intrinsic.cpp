#include "heatgeo/intrinsic.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <queue>
#include <utility>

#include "heatgeo/topology.h"
#include "intrinsic_halfedges.h"
#include "plane.h"

namespace heatgeo::core {
namespace {

using detail::apex;
using detail::cross;
using detail::dot;
using detail::finished;
using detail::flipAll;
using detail::Halfedges;
using detail::kBlocked;
using detail::kBoundary;
using detail::norm;
using detail::unglued;
using detail::Vec2;

constexpr double kPi = 3.14159265358979323846;

// `sorted`: sortedHalfedges(faces), if the caller has it.
}  // namespace

Halfedges detail::unglued(const std::vector<Triangle>& faces, const EdgeLengths& lengths) {
  Halfedges he;
  const std::size_t nh = faces.size() * 3;
  he.tail.resize(nh);
  he.twin.assign(nh, kBlocked);
  he.length.resize(nh);
  for (std::size_t f = 0; f < faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      he.tail[3 * f + k] = faces[f][k];
      he.length[3 * f + k] = lengths.lengths[f][(k + 2) % 3];
    }
  }
  return he;
}

namespace {

Halfedges build(const std::vector<Triangle>& faces, const EdgeLengths& lengths,
                const SortedHalfedges* sorted = nullptr) {
  Halfedges he = unglued(faces, lengths);
  // Halfedges grouped by edge, each group by slot.
  SortedHalfedges own;
  if (sorted == nullptr) {
    own = sortedHalfedges(faces);
    sorted = &own;
  }
  const std::vector<std::uint64_t>& keys = sorted->keys;
  const std::vector<std::uint32_t>& slots = sorted->slots;
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i + 1;
    while (j < keys.size() && keys[j] == keys[i]) ++j;
    // Exactly two opposite halfedges: a manifold, consistently oriented edge.
    if (j - i == 2 && he.tail[slots[i]] != he.tail[slots[i + 1]]) {
      he.twin[slots[i]] = slots[i + 1];
      he.twin[slots[i + 1]] = slots[i];
    } else if (j - i == 1) {
      he.twin[slots[i]] = kBoundary;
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

// cotOpposite of every halfedge, with one area per face rather than one per
// side (triangleArea does not depend on the order of its sides, so the values
// are cotOpposite's, bit for bit): the edge checks dominate the flips' time
// on meshes that need few flips.
std::vector<double> cotangents(const Halfedges& he) {
  std::vector<double> cot(he.tail.size());
  for (std::size_t f = 0; f < he.numFaces(); ++f) {
    const double l0 = he.length[3 * f], l1 = he.length[3 * f + 1], l2 = he.length[3 * f + 2];
    const double area = triangleArea(l0, l1, l2);
    if (!(area > 0)) {
      cot[3 * f] = cot[3 * f + 1] = cot[3 * f + 2] = 0.0;
      continue;
    }
    // As cotOpposite: the side itself, then the next two in cyclic order.
    cot[3 * f] = (l1 * l1 + l2 * l2 - l0 * l0) / (4.0 * area);
    cot[3 * f + 1] = (l2 * l2 + l0 * l0 - l1 * l1) / (4.0 * area);
    cot[3 * f + 2] = (l0 * l0 + l1 * l1 - l2 * l2) / (4.0 * area);
  }
  return cot;
}

// The angle opposite side c of a triangle with sides a, b, c (atan2 of the
// cotangent's parts: accurate for needles, where acos of the law of cosines
// is not).
double angleOpposite(double a, double b, double c) {
  return std::atan2(4.0 * triangleArea(a, b, c), a * a + b * b - c * c);
}

constexpr double kDelaunayTolerance = 1e-12;

struct Slot {
  std::uint32_t tail;
  std::int64_t twin;
  double length;
};

Slot slotOf(const Halfedges& he, std::size_t h) {
  return {he.tail[h], he.twin[h], he.length[h]};
}

// Writes a halfedge into `slot`, re-pointing its twin's back link.
void put(Halfedges& he, std::size_t slot, const Slot& s) {
  he.tail[slot] = s.tail;
  he.twin[slot] = s.twin;
  he.length[slot] = s.length;
  if (s.twin == kBoundary && !he.boundary_out.empty()) {
    he.boundary_out[s.tail] = static_cast<std::int64_t>(slot);
  }
  if (s.twin >= 0) he.twin[static_cast<std::size_t>(s.twin)] = static_cast<std::int64_t>(slot);
}

void link(Halfedges& he, std::size_t a, std::size_t b) {
  he.twin[a] = static_cast<std::int64_t>(b);
  he.twin[b] = static_cast<std::int64_t>(a);
}

// Flips edges until Delaunay. The queue holds edges by their smaller slot.
// `touched`, when given, collects the faces the flips rewrote.
class Flipper {
 public:
  explicit Flipper(Halfedges& he, bool allow_loops = false) : he_(he), allow_loops_(allow_loops) {}
  // Keeps every halfedge's cotangent from cotangents() and recomputes only
  // those of the faces a flip rewrites: for a first pass over all edges, when
  // nothing but this flipper changes `he` (not while refining, whose splits
  // rewrite faces themselves).
  void cacheCotangents() { cot_ = cotangents(he_); }

  void push(std::size_t h) {
    if (he_.twin[h] < 0) return;
    const std::size_t e = std::min(h, static_cast<std::size_t>(he_.twin[h]));
    if (queued_.size() < he_.tail.size()) queued_.resize(he_.tail.size(), 0);
    if (!queued_[e]) {
      queued_[e] = 1;
      queue_.push_back(e);
    }
  }

  // Returns false when the flip budget ran out.
  bool run(std::size_t max_flips, std::size_t& flips, std::vector<std::size_t>* touched) {
    while (!queue_.empty()) {
      if (flips >= max_flips) return false;
      const std::size_t h = queue_.front();
      queue_.pop_front();
      queued_[h] = 0;
      if (he_.twin[h] < 0) continue;
      const auto t = static_cast<std::size_t>(he_.twin[h]);
      if (cot(h) + cot(t) >= -kDelaunayTolerance) continue;
      if (!flip(h, t)) continue;
      ++flips;
      if (touched) {
        touched->push_back(h / 3);
        touched->push_back(t / 3);
      }
    }
    return true;
  }

 private:
  double cot(std::size_t h) {
    if (h >= cot_.size()) return cotOpposite(he_, h);
    if (std::isnan(cot_[h])) cot_[h] = cotOpposite(he_, h);
    return cot_[h];
  }

  bool flip(std::size_t h, std::size_t t) {
    Halfedges& he = he_;
    // Face A = (i, j, k) with h: i→j; face B = (j, i, l) with t: j→i.
    const std::size_t h1 = Halfedges::next(h), h2 = Halfedges::next(h1);
    const std::size_t t1 = Halfedges::next(t), t2 = Halfedges::next(t1);
    const std::uint32_t k = he.tail[h2], l = he.tail[t2];
    if (k == l && !allow_loops_) return false;  // the new edge would be a loop: refuse
    if (h / 3 == t / 3) return false;  // a face glued to itself (a tufted cover can have them)
    // Lay the two triangles out in the plane and measure the diagonal kl.
    const double c = he.length[h];
    const double a = he.length[h1], b = he.length[h2];  // |jk|, |ki|
    const double d = he.length[t1], e = he.length[t2];  // |il|, |lj|
    const double xk = (c * c + b * b - a * a) / (2 * c);
    const double yk = std::sqrt(std::max(0.0, b * b - xk * xk));
    const double xl = (c * c + d * d - e * e) / (2 * c);
    const double yl = -std::sqrt(std::max(0.0, d * d - xl * xl));
    const double kl = std::hypot(xk - xl, yk - yl);
    if (!(kl > 0) || !std::isfinite(kl)) return false;

    // A' = (k, i, l): k→i, i→l, l→k.   B' = (l, j, k): l→j, j→k, k→l. With a loop
    // (k = l) two moved halfedges can be glued to each other: link their new places.
    const std::size_t fa = h - h % 3, fb = t - t % 3, from[4] = {h2, t1, t2, h1},
                      to[4] = {fa, fa + 1, fb, fb + 1};
    Slot moved[4];
    for (int m = 0; m < 4; ++m) {
      moved[m] = slotOf(he, from[m]);
      const std::size_t* q = std::find(from, from + 4, static_cast<std::size_t>(moved[m].twin));
      if (moved[m].twin >= 0 && q != from + 4) moved[m].twin = std::int64_t(to[q - from]);
    }
    for (int m = 0; m < 4; ++m) put(he, to[m], moved[m]);
    he.tail[fa + 2] = l;
    he.tail[fb + 2] = k;
    he.length[fa + 2] = he.length[fb + 2] = kl;
    link(he, fa + 2, fb + 2);
    if (!cot_.empty()) {
      for (std::size_t s = 0; s < 3; ++s) cot_[fa + s] = cot_[fb + s] = kUnknownCot;
    }
    // Slots moved, so requeue the four outer edges by their new places.
    for (std::size_t slot : {fa + 0, fa + 1, fb + 0, fb + 1}) push(slot);
    return true;
  }

  static constexpr double kUnknownCot = std::numeric_limits<double>::quiet_NaN();

  Halfedges& he_;
  bool allow_loops_ = false;
  std::deque<std::size_t> queue_;
  std::vector<char> queued_;
  std::vector<double> cot_;  // see cacheCotangents; NaN: recompute
};

std::size_t flipBudget(const Halfedges& he) {
  return 50 * (he.tail.size() / 2 + 1) + 1000;
}

IntrinsicTriangulation output(const Halfedges& he, const EdgeLengths& lengths) {
  IntrinsicTriangulation out;
  const std::size_t nf = he.numFaces();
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
  const std::vector<double> cot = cotangents(he);
  out.edges.reserve(he.tail.size() / 2 + he.tail.size() / 16);
  for (std::size_t h = 0; h < he.tail.size(); ++h) {
    const std::int64_t twin = he.twin[h];
    if (twin >= 0 && static_cast<std::size_t>(twin) < h) continue;  // listed from its twin
    const std::uint32_t a = he.tail[h], b = he.head(h);
    out.edges.push_back((std::uint64_t{std::min(a, b)} << 32) | std::max(a, b));
    if (twin >= 0 && cot[h] + cot[static_cast<std::size_t>(twin)] < -kDelaunayTolerance) {
      ++out.non_delaunay_edges;
    }
  }
  return out;
}

}  // namespace

void detail::flipAll(Halfedges& he, std::size_t& flips, bool allow_loops) {
  Flipper flipper(he, allow_loops);
  flipper.cacheCotangents();
  for (std::size_t h = 0; h < he.tail.size(); ++h) {
    if (he.twin[h] >= 0 && static_cast<std::size_t>(he.twin[h]) > h) flipper.push(h);
  }
  flipper.run(flipBudget(he), flips, nullptr);
}

namespace {

Halfedges flipped(const Mesh& mesh, const EdgeLengths& lengths, const SortedHalfedges* sorted,
                  std::size_t& flips) {
  Halfedges he = build(mesh.faces, lengths, sorted);
  flipAll(he, flips);
  return he;
}

}  // namespace

IntrinsicTriangulation detail::finished(const Halfedges& he, const EdgeLengths& lengths,
                                        std::size_t flips, std::size_t num_vertices) {
  IntrinsicTriangulation out = output(he, lengths);
  out.flips = flips;
  out.num_vertices = num_vertices;
  return out;
}

namespace {

// ---- Refinement ----

// Corner k of face f laid out counterclockwise: corner 0 at the origin,
// corner 1 on the +x axis.
std::array<Vec2, 3> layout(const Halfedges& he, std::size_t f) {
  const double l01 = he.length[3 * f], l12 = he.length[3 * f + 1], l20 = he.length[3 * f + 2];
  const double x = (l01 * l01 + l20 * l20 - l12 * l12) / (2 * l01);
  return {Vec2{0, 0}, Vec2{l01, 0}, Vec2{x, std::sqrt(std::max(0.0, l20 * l20 - x * x))}};
}

struct FaceShape {
  double min_angle;
  double circumradius;
};

FaceShape shape(const Halfedges& he, std::size_t f) {
  const double l0 = he.length[3 * f], l1 = he.length[3 * f + 1], l2 = he.length[3 * f + 2];
  const double area = triangleArea(l0, l1, l2);
  const double m =
      std::min({angleOpposite(l1, l2, l0), angleOpposite(l2, l0, l1), angleOpposite(l0, l1, l2)});
  return {m, area > 0 ? l0 * l1 * l2 / (4 * area) : std::numeric_limits<double>::infinity()};
}

// Where a straight line from a point of a face ends, walking across the
// unfolded triangulation.
struct TraceEnd {
  enum Kind { kInFace, kOnEdge, kHitBoundary, kFailed } kind = kFailed;
  std::size_t face = 0;
  std::array<Vec2, 3> corners;  // the end face's layout (kInFace, kOnEdge)
  Vec2 point;                   // the end point in that layout
  std::size_t halfedge = 0;     // kOnEdge: the edge it lies on; kHitBoundary: the edge hit
  std::array<Vec2, 2> hit;      // kHitBoundary: the hit edge's ends, in the start face's frame
};

TraceEnd trace(const Halfedges& he, std::size_t f, Vec2 p, Vec2 target, std::size_t max_steps) {
  // Relative tolerances: a point this close to an edge is on it, this close
  // to a corner is at it (a trace through a vertex is refused).
  constexpr double kOnEdge = 1e-9;
  constexpr double kAtCorner = 1e-7;
  TraceEnd end;
  std::array<Vec2, 3> c = layout(he, f);
  int entry = -1;
  for (std::size_t step = 0; step < max_steps; ++step) {
    const double area2 = cross(c[1] - c[0], c[2] - c[0]);
    if (!(area2 > 0)) return end;
    std::array<double, 3> w;  // barycentric coordinates of the target
    for (int k = 0; k < 3; ++k)
      w[k] = cross(c[(k + 1) % 3] - target, c[(k + 2) % 3] - target) / area2;
    if (w[0] >= -kOnEdge && w[1] >= -kOnEdge && w[2] >= -kOnEdge) {
      int small = 0, which = 0;
      for (int k = 0; k < 3; ++k) {
        if (w[k] < kAtCorner) {
          ++small;
          which = k;
        }
      }
      if (small >= 2) return end;  // at an existing vertex
      end.face = f;
      end.corners = c;
      end.point = target;
      if (small == 1) {  // snapped onto the edge opposite corner `which`
        end.kind = TraceEnd::kOnEdge;
        end.halfedge = 3 * f + (which + 1) % 3;
      } else {
        end.kind = TraceEnd::kInFace;
      }
      return end;
    }
    // The edge through which the segment p→target leaves.
    const Vec2 d = target - p;
    int exit = -1;
    double best_t = std::numeric_limits<double>::infinity(), exit_s = 0;
    for (int e = 0; e < 3; ++e) {
      if (e == entry) continue;
      const Vec2 a = c[e], edge = c[(e + 1) % 3] - c[e];
      const double denom = cross(d, edge);
      if (!(std::abs(denom) > 0)) continue;
      const double t = cross(a - p, edge) / denom;
      const double s = cross(a - p, d) / denom;
      if (s < -kAtCorner || s > 1 + kAtCorner || !(t > -kOnEdge) || t >= best_t) continue;
      best_t = t;
      exit = e;
      exit_s = s;
    }
    if (exit < 0) return end;
    if (exit_s < kAtCorner || exit_s > 1 - kAtCorner) return end;  // through a vertex
    const std::size_t hx = 3 * f + static_cast<std::size_t>(exit);
    if (he.twin[hx] == kBoundary) {
      end.kind = TraceEnd::kHitBoundary;
      end.face = f;
      end.halfedge = hx;
      end.hit = {c[exit], c[(exit + 1) % 3]};
      return end;
    }
    if (he.twin[hx] < 0) return end;  // nonmanifold or inconsistently oriented
    // Unfold the next face across the edge: its halfedge runs the other way.
    const auto tw = static_cast<std::size_t>(he.twin[hx]);
    const std::size_t g = tw / 3;
    const int el = static_cast<int>(tw % 3);
    std::array<Vec2, 3> next;
    next[el] = c[(exit + 1) % 3];
    next[(el + 1) % 3] = c[exit];
    next[(el + 2) % 3] = apex(next[el], next[(el + 1) % 3], he.length[3 * g + (el + 2) % 3],
                              he.length[3 * g + (el + 1) % 3]);
    p = c[exit] + exit_s * (c[(exit + 1) % 3] - c[exit]);
    c = next;
    f = g;
    entry = el;
  }
  return end;
}

class Refiner {
 public:
  Refiner(Halfedges& he, std::size_t num_vertices, const RefineOptions& options, double h,
          std::size_t& flips)
      : he_(he), flipper_(he), flips_(flips), n_(num_vertices), options_(options) {
    he_.boundary_out.assign(n_, -1);
    for (std::size_t slot = 0; slot < he_.tail.size(); ++slot) {
      if (he_.twin[slot] == kBoundary) {
        he_.boundary_out[he_.tail[slot]] = static_cast<std::int64_t>(slot);
      }
    }
    floored_.assign(he_.numFaces(), 0);
    min_angle_ = options.min_angle_degrees * kPi / 180.0;
    min_radius_ = options.min_circumradius * h;
    max_radius_ = options.max_circumradius > 0 ? options.max_circumradius * h
                                               : std::numeric_limits<double>::infinity();
    budget_ = static_cast<std::size_t>(options.budget * static_cast<double>(n_)) + 16;
    // Total angle at each vertex (flips and insertions leave the input's
    // unchanged; a new vertex is flat: 2π inside, π on a boundary edge).
    cone_.assign(n_, 0.0);
    for (std::size_t f = 0; f < he_.numFaces(); ++f) {
      const double l0 = he_.length[3 * f], l1 = he_.length[3 * f + 1], l2 = he_.length[3 * f + 2];
      cone_[he_.tail[3 * f]] += angleOpposite(l0, l2, l1);
      cone_[he_.tail[3 * f + 1]] += angleOpposite(l0, l1, l2);
      cone_[he_.tail[3 * f + 2]] += angleOpposite(l1, l2, l0);
    }
  }

  void run(IntrinsicTriangulation& out) {
    for (std::size_t f = 0; f < he_.numFaces(); ++f) consider(f);
    const std::size_t max_pops = 64 * (he_.numFaces() + budget_) + 1000;
    std::vector<std::size_t> touched;
    for (std::size_t pops = 0; !queue_.empty() && pops < max_pops && inserted_ < budget_; ++pops) {
      const auto [radius, f] = queue_.top();
      queue_.pop();
      const FaceShape s = shape(he_, f);
      if (s.circumradius != radius || !bad(s)) continue;  // stale
      if (smallCone(f)) continue;
      touched.clear();
      hit_floor_ = false;
      const Insertion result = insertCircumcenter(f, touched);
      for (std::size_t g : touched) consider(g);
      if (result == Insertion::kNone && hit_floor_) floored_[f] = 1;
      if (result == Insertion::kBoundarySplit) consider(f);  // f may still be there
      if (!flips_left_) break;
    }
    out.num_vertices = n_;
    out.inserted = inserted_;
    out.inserted_on_boundary = std::move(on_boundary_);
    // Why each face still below the bound was left (by the first guard that
    // applies to it).
    for (std::size_t f = 0; f < he_.numFaces(); ++f) {
      const FaceShape s = shape(he_, f);
      if (!bad(s)) continue;
      if (smallCone(f)) {
        ++out.left_small_cone;
      } else if (!(s.circumradius >= min_radius_) || !std::isfinite(s.circumradius) ||
                 floored_[f]) {
        ++out.left_small;
      } else if (inserted_ >= budget_ || !queue_.empty()) {
        ++out.left_budget;
      } else {
        ++out.left_trace;
      }
    }
  }

 private:
  bool smallCone(std::size_t f) const {
    constexpr double kMinCone = kPi / 3;  // 60°, as geometry-central
    for (int k = 0; k < 3; ++k) {
      if (cone_[he_.tail[3 * f + k]] < kMinCone) return true;
    }
    return false;
  }

  bool bad(const FaceShape& s) const {
    return s.min_angle < min_angle_ || s.circumradius > max_radius_;
  }

  void consider(std::size_t f) {
    floored_[f] = 0;
    const FaceShape s = shape(he_, f);
    if (!bad(s)) return;
    if (!(s.circumradius >= min_radius_) || !std::isfinite(s.circumradius)) return;
    queue_.push({s.circumradius, f});
  }

  enum class Insertion { kNone, kInserted, kBoundarySplit };

  Insertion insertCircumcenter(std::size_t f, std::vector<std::size_t>& touched) {
    const std::array<Vec2, 3> c = layout(he_, f);
    // Circumcenter of the layout.
    const Vec2 b = c[1], q = c[2];
    const double d = 2 * (b.x * q.y - b.y * q.x);
    if (!(std::abs(d) > 0)) return Insertion::kNone;
    const double b2 = b.x * b.x + b.y * b.y, q2 = q.x * q.x + q.y * q.y;
    const Vec2 center{(q.y * b2 - b.y * q2) / d, (b.x * q2 - q.x * b2) / d};
    const Vec2 centroid = (1.0 / 3.0) * (c[0] + c[1] + c[2]);
    const TraceEnd end = trace(he_, f, centroid, center, 4 * he_.numFaces() + 16);
    // Ruppert's rule: a new vertex inside the diametral circle of a boundary
    // edge (of the face it lands in) is not inserted; the edge is split
    // instead. Otherwise it would force splits down to its own distance from
    // the boundary.
    if (end.kind == TraceEnd::kInFace || end.kind == TraceEnd::kOnEdge) {
      for (int k = 0; k < 3; ++k) {
        const std::size_t e = 3 * end.face + static_cast<std::size_t>(k);
        if (he_.twin[e] != kBoundary) continue;
        if (dot(end.point - end.corners[k], end.point - end.corners[(k + 1) % 3]) < 0) {
          return splitBoundary(e, touched) ? Insertion::kBoundarySplit : Insertion::kNone;
        }
      }
    }
    bool inserted = false;
    switch (end.kind) {
      case TraceEnd::kFailed:
        return Insertion::kNone;
      case TraceEnd::kHitBoundary: {
        // Ruppert's rule: the circumcenter lies beyond a boundary edge, which
        // then has a corner of f inside its diametral circle (for a
        // Delaunay f). Split it, and its halves while they stay encroached.
        // If no corner encroaches (a curved surface can do that), leave f:
        // halving the edge where the line crosses it could go on forever.
        const auto [ea, eb] = end.hit;
        bool encroached = false;
        for (const Vec2& corner : c) encroached |= dot(corner - ea, corner - eb) < 0;
        if (!encroached) return Insertion::kNone;
        return splitBoundary(end.halfedge, touched) ? Insertion::kBoundarySplit : Insertion::kNone;
      }
      case TraceEnd::kOnEdge: {
        const std::size_t h = end.halfedge;
        const int k = static_cast<int>(h % 3);
        const Vec2 a = end.corners[k], e = end.corners[(k + 1) % 3];
        const double s = std::clamp(norm(end.point - a) / norm(e - a), 0.0, 1.0);
        if (he_.twin[h] == kBlocked) return Insertion::kNone;
        if (he_.twin[h] == kBoundary) {
          return splitBoundary(h, touched) ? Insertion::kBoundarySplit : Insertion::kNone;
        }
        inserted = splitEdge(h, s, touched);
        break;
      }
      case TraceEnd::kInFace: {
        std::array<double, 3> r;
        for (int k = 0; k < 3; ++k) r[k] = norm(end.point - end.corners[k]);
        inserted = splitFace(end.face, r, touched);
        break;
      }
    }
    if (!inserted) return Insertion::kNone;
    flip(touched);
    return Insertion::kInserted;
  }

  void flip(std::vector<std::size_t>& touched) {
    if (!flipper_.run(flipBudget(he_) + flips_, flips_, &touched)) flips_left_ = false;
  }

  // Splits boundary edge h at its midpoint, then each half whose opposite
  // angle is obtuse (in a Delaunay triangulation: some vertex lies in its
  // diametral circle), down to the size floor.
  bool splitBoundary(std::size_t h, std::vector<std::size_t>& touched) {
    std::vector<std::size_t> todo{h};
    bool any = false;
    while (!todo.empty() && inserted_ < budget_ && flips_left_) {
      const std::size_t e = todo.back();
      todo.pop_back();
      if (he_.twin[e] != kBoundary) continue;
      if (!(he_.length[e] >= 2 * min_radius_)) {
        hit_floor_ = hit_floor_ || e == h;
        continue;
      }
      const std::uint32_t a = he_.tail[e];
      if (!splitEdge(e, 0.5, touched)) continue;
      any = true;
      const auto m = static_cast<std::uint32_t>(n_ - 1);
      flip(touched);
      // The halves a→m and m→b, wherever the flips moved their slots.
      for (const std::uint32_t from : {a, m}) {
        const std::int64_t half = he_.boundary_out[from];
        if (half < 0) continue;
        const auto hs = static_cast<std::size_t>(half);
        const bool ours =
            he_.twin[hs] == kBoundary && he_.tail[hs] == from && (from == m || he_.head(hs) == m);
        if (ours && cotOpposite(he_, hs) < -kDelaunayTolerance) todo.push_back(hs);
      }
    }
    return any;
  }

  std::uint32_t newVertex(double cone) {
    cone_.push_back(cone);
    he_.boundary_out.push_back(-1);
    ++inserted_;
    return static_cast<std::uint32_t>(n_++);
  }

  std::size_t newFace() {
    const std::size_t f = he_.numFaces();
    he_.tail.resize(he_.tail.size() + 3);
    he_.twin.resize(he_.twin.size() + 3, kBlocked);
    he_.length.resize(he_.length.size() + 3);
    floored_.push_back(0);
    return f;
  }

  // A new vertex inside face f at distances r[k] from its corners (1 → 3).
  bool splitFace(std::size_t f, const std::array<double, 3>& r, std::vector<std::size_t>& touched) {
    const double floor = 1e-9 * min_radius_;
    if (!(std::min({r[0], r[1], r[2]}) > floor)) return false;
    const std::uint32_t v0 = he_.tail[3 * f], v1 = he_.tail[3 * f + 1], v2 = he_.tail[3 * f + 2];
    const Slot s12 = slotOf(he_, 3 * f + 1), s20 = slotOf(he_, 3 * f + 2);
    const std::uint32_t v = newVertex(2 * kPi);
    const std::size_t g1 = newFace(), g2 = newFace();
    // F = (v0, v1, v), G1 = (v1, v2, v), G2 = (v2, v0, v).
    put(he_, 3 * f + 1, {v1, kBlocked, r[1]});
    put(he_, 3 * f + 2, {v, kBlocked, r[0]});
    put(he_, 3 * g1 + 0, s12);
    put(he_, 3 * g1 + 1, {v2, kBlocked, r[2]});
    put(he_, 3 * g1 + 2, {v, kBlocked, r[1]});
    put(he_, 3 * g2 + 0, s20);
    put(he_, 3 * g2 + 1, {v0, kBlocked, r[0]});
    put(he_, 3 * g2 + 2, {v, kBlocked, r[2]});
    link(he_, 3 * f + 1, 3 * g1 + 2);
    link(he_, 3 * g1 + 1, 3 * g2 + 2);
    link(he_, 3 * g2 + 1, 3 * f + 2);
    (void)v1;
    for (std::size_t h : {3 * f, 3 * g1, 3 * g2}) flipper_.push(h);
    touched.insert(touched.end(), {f, g1, g2});
    return true;
  }

  // A new vertex on the edge of halfedge h, at s·|h| from its tail: 2 → 4,
  // or 1 → 2 on a boundary edge.
  bool splitEdge(std::size_t h, double s, std::vector<std::size_t>& touched) {
    const double len = he_.length[h];
    if (!(s * len > 1e-9 * min_radius_ && (1 - s) * len > 1e-9 * min_radius_)) return false;
    const std::int64_t twin = he_.twin[h];
    if (twin == kBlocked) return false;
    // Stewart's theorem: the distance from a point on side ab to the apex.
    auto apexDistance = [&](double to_tail, double to_head) {
      return std::sqrt(std::max(
          0.0, (1 - s) * to_tail * to_tail + s * to_head * to_head - s * (1 - s) * len * len));
    };
    const std::size_t fa = h / 3, h1 = Halfedges::next(h), h2 = Halfedges::next(h1);
    const std::uint32_t a = he_.tail[h], b = he_.tail[h1], c = he_.tail[h2];
    const Slot s_bc = slotOf(he_, h1), s_ca = slotOf(he_, h2);
    const double mc = apexDistance(s_ca.length, s_bc.length);
    const std::uint32_t m = newVertex(twin >= 0 ? 2 * kPi : kPi);
    const std::size_t ga = newFace();
    const std::int64_t outer = twin >= 0 ? kBlocked : kBoundary;
    // A1 = (a, m, c) in fa, A2 = (m, b, c) in ga.
    put(he_, 3 * fa + 0, {a, outer, s * len});
    put(he_, 3 * fa + 1, {m, kBlocked, mc});
    put(he_, 3 * fa + 2, s_ca);
    put(he_, 3 * ga + 0, {m, outer, (1 - s) * len});
    put(he_, 3 * ga + 1, s_bc);
    put(he_, 3 * ga + 2, {c, kBlocked, mc});
    link(he_, 3 * fa + 1, 3 * ga + 2);
    touched.insert(touched.end(), {fa, ga});
    flipper_.push(3 * fa + 2);
    flipper_.push(3 * ga + 1);
    if (twin < 0) {
      on_boundary_.push_back(m);
      return true;
    }
    // The other side: t runs b→a in face B = (b, a, d).
    const auto t = static_cast<std::size_t>(twin);
    const std::size_t fb = t / 3, t1 = Halfedges::next(t), t2 = Halfedges::next(t1);
    const std::uint32_t d = he_.tail[t2];
    const Slot s_ad = slotOf(he_, t1), s_db = slotOf(he_, t2);
    const double md = apexDistance(s_ad.length, s_db.length);
    const std::size_t gb = newFace();
    // B1 = (b, m, d) in fb, B2 = (m, a, d) in gb.
    put(he_, 3 * fb + 0, {b, kBlocked, (1 - s) * len});
    put(he_, 3 * fb + 1, {m, kBlocked, md});
    put(he_, 3 * fb + 2, s_db);
    put(he_, 3 * gb + 0, {m, kBlocked, s * len});
    put(he_, 3 * gb + 1, s_ad);
    put(he_, 3 * gb + 2, {d, kBlocked, md});
    link(he_, 3 * fa + 0, 3 * gb + 0);
    link(he_, 3 * ga + 0, 3 * fb + 0);
    link(he_, 3 * fb + 1, 3 * gb + 2);
    touched.insert(touched.end(), {fb, gb});
    flipper_.push(3 * fb + 2);
    flipper_.push(3 * gb + 1);
    return true;
  }

  Halfedges& he_;
  Flipper flipper_;
  std::size_t& flips_;
  bool flips_left_ = true;
  // Faces whose circumcenter asked for a boundary split under the size
  // floor (left as they are: counted with left_small).
  std::vector<char> floored_;
  bool hit_floor_ = false;
  std::size_t n_;
  RefineOptions options_;
  double min_angle_ = 0, min_radius_ = 0, max_radius_ = 0;
  std::size_t budget_ = 0, inserted_ = 0;
  std::vector<double> cone_;
  std::vector<std::uint32_t> on_boundary_;
  // Largest circumradius first, as geometry-central: big bad faces first
  // keep the insertions few and well spread.
  std::priority_queue<std::pair<double, std::size_t>> queue_;
};

}  // namespace

IntrinsicTriangulation intrinsicDelaunay(const Mesh& mesh, const EdgeLengths& lengths,
                                         const SortedHalfedges* sorted) {
  std::size_t flips = 0;
  const Halfedges he = flipped(mesh, lengths, sorted, flips);
  return finished(he, lengths, flips, mesh.vertices.size());
}

IntrinsicTriangulation detail::refineFlipped(Halfedges& he, std::size_t num_vertices,
                                             const RefineOptions& options,
                                             const EdgeLengths& lengths, std::size_t flips) {
  const auto start = std::chrono::steady_clock::now();
  IntrinsicTriangulation out;  // the refiner's counts, then its triangulation
  Refiner(he, num_vertices, options, lengths.mean_edge_length, flips).run(out);
  IntrinsicTriangulation triangulation = output(he, lengths);
  out.faces = std::move(triangulation.faces);
  out.lengths = std::move(triangulation.lengths);
  out.edges = std::move(triangulation.edges);
  out.non_delaunay_edges = triangulation.non_delaunay_edges;
  out.flips = flips;
  out.refined = true;
  out.refine_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return out;
}

IntrinsicTriangulation intrinsicDelaunayRefined(const Mesh& mesh, const EdgeLengths& lengths,
                                                const RefineOptions& options,
                                                const SortedHalfedges* sorted) {
  std::size_t flips = 0;
  Halfedges he = flipped(mesh, lengths, sorted, flips);
  // The share of faces under the angle bound, without trigonometry: the
  // smallest angle is opposite the shortest side a, and θ < bound exactly
  // when cos θ = (b² + c² - a²) / 2bc > cos(bound).
  const double cos_bound = std::cos(options.min_angle_degrees * kPi / 180.0);
  std::size_t bad = 0;
  for (std::size_t f = 0; f < he.numFaces(); ++f) {
    std::array<double, 3> l{he.length[3 * f], he.length[3 * f + 1], he.length[3 * f + 2]};
    std::sort(l.begin(), l.end());
    bad += l[1] * l[1] + l[2] * l[2] - l[0] * l[0] > 2 * l[1] * l[2] * cos_bound;
  }
  const double bad_fraction =
      he.numFaces() ? static_cast<double>(bad) / static_cast<double>(he.numFaces()) : 0.0;
  IntrinsicTriangulation out =
      options.min_bad_fraction > 0 && !(bad_fraction > options.min_bad_fraction)
          ? finished(he, lengths, flips, mesh.vertices.size())
          : refineFlipped(he, mesh.vertices.size(), options, lengths, flips);
  out.bad_fraction = bad_fraction;
  return out;
}

std::vector<double> minimumAngles(const EdgeLengths& lengths) {
  std::vector<double> out;
  out.reserve(lengths.lengths.size());
  for (const auto& l : lengths.lengths) {
    out.push_back(std::min({angleOpposite(l[1], l[2], l[0]), angleOpposite(l[2], l[0], l[1]),
                            angleOpposite(l[0], l[1], l[2])}));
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
