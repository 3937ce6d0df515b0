// One exact query: windows from a priority queue, least distance first
// (Xin & Wang 2009, Sec. 4), each unfolded into the face across its edge and
// split at that face's third corner into at most two children (Chen & Han
// 1990). A window carries its source unfolded into its edge's frame, so
// every distance is one straight segment in the plane plus the source's own
// distance: no error accumulates beyond that of the frame changes.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <vector>

#include "exact/exact_impl.h"
#include "exact/queue.h"
#include "exact/trim.h"
#include "tuning.h"

namespace heatgeo::core::exact {
namespace {

using Impl = ExactGeodesics::Impl;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

struct Window {
  double key;         // least distance over the interval: sigma + |S, [b0, b1]|
  double b0, b1;      // the interval on halfedge h, 0 <= b0 <= b1 <= len[h]
  double sx, sy;      // the unfolded source in h's frame, sy <= 0
  double sigma;       // the source's own distance from the nearest real source
  std::uint32_t h;    // kNone: a vertex event (src emits when its distance is final)
  std::uint32_t src;  // the pseudo-source vertex, kNone for a surface-point source
};

// The windows an edge keeps, in the frame of the edge's own halfedge
// (Impl::edge_half), whole as they were created: each is a real path to
// every point of its interval, so it may cut any later window there. An
// edge's records are oldest first in chunks, linked in order: a comparison
// scans a few records side by side rather than chasing a link per record,
// and the run allocates blocks of chunks, not a vector per edge. The fields
// the scan tests are arrays of their own, so it reads only them until a
// record overlaps.
struct Chunk {
  static constexpr std::size_t kSize = tuning::kExactRecordChunk;
  std::array<double, kSize> least;  // the least distance over [b0, b1]
  std::array<double, kSize> b0, b1;
  std::array<Front, kSize> front;
  // The least of `least`, the least b0 and the largest b1 over the chunk's
  // records: a chunk of windows that lie elsewhere on the edge is skipped
  // whole (a chunk's windows were made about the same time, so they tend to
  // lie side by side).
  double least_all, lo_all, hi_all;
  std::uint32_t count;
  Chunk* next;  // the edge's next chunk, nullptr for its last
};

Point2 sub(Point2 a, Point2 b) {
  return {a.x - b.x, a.y - b.y};
}
double dot(Point2 a, Point2 b) {
  return a.x * b.x + a.y * b.y;
}
double cross(Point2 a, Point2 b) {
  return a.x * b.y - a.y * b.x;
}
double hypot2(double x, double y) {
  return std::sqrt(x * x + y * y);
}
double norm(Point2 a) {
  return std::sqrt(a.x * a.x + a.y * a.y);
}

// Where the ray from s through (x, 0) meets segment pq, as the fraction of
// the way from p to q (clamped to the segment; p for a ray parallel to it).
double hit(Point2 s, double x, Point2 p, Point2 q) {
  const Point2 d{x - s.x, -s.y};
  const Point2 e = sub(q, p);
  const double den = cross(e, d);
  const double u = den != 0 ? cross(sub(s, p), d) / den : 0.0;
  return std::clamp(u, 0.0, 1.0);
}

// Distance from s to the segment [b0, b1] of the x axis.
double segmentDistance(double sx, double sy, double b0, double b1) {
  const double x = std::clamp(sx, b0, b1);
  return hypot2(x - sx, sy);
}

// The current face in some frame: the positions of its corners.
struct Layout {
  std::uint32_t face;
  Point2 corner[3];  // corner k of the face
};

class Run {
 public:
  Run(const Impl& impl, const ExactOptions& options)
      : m_(impl), options_(options), dist_(impl.mesh.vertices.size(), kInf) {}

  void addSource(const Source& src);
  void run();
  std::vector<double> take() { return std::move(dist_); }
  ExactStats stats;

 private:
  void relax(std::uint32_t v, double d, double back = kNan);
  // Corner j of the laid-out face reached at distance d by the straight
  // segment from s (a point in the layout's frame). Most calls find the
  // corner nearer already: that test is inlined where it is called.
  void relaxFrom(const Layout& at, int j, double d, Point2 s, double lo = -std::numbers::pi) {
    const std::uint32_t v = m_.mesh.faces[at.face][j];
    if (d < dist_[v]) relaxCorner(at, j, v, d, s, lo);
  }
  void relaxCorner(const Layout& at, int j, std::uint32_t v, double d, Point2 s, double lo);
  double backAngle(const Layout& at, int j, Point2 s, double lo) const;
  void emitFromVertex(std::uint32_t v, double sigma);
  void emitCone(const Layout& at, int k, double from, double to, double corner, double sigma,
                std::uint32_t v);
  void emitFromPoint(const Layout& at, Point2 p, std::uint32_t skip_corner);
  void child(const Layout& at, int k, double f0, double f1, Point2 s, double sigma,
             std::uint32_t src);
  bool prunable(const Window& w, std::uint32_t tail, std::uint32_t head, Point2 other,
                std::uint32_t other_vertex, double d0, double d1) const;
  void propagate(const Window& w);
  void push(const Window& w);
  void record(std::uint32_t edge, const Front& f, Interval span, double least);
  std::size_t bytesNow() const;
  void admit(const Window& w, double most);
  Front canonical(const Window& w, Interval& span) const;
  Window fromCanonical(const Window& w, Interval span) const;
  void cutByEdge(const Front& f, double most, std::uint32_t edge, Pieces& pieces) const;
  Layout faceLayout(std::uint32_t h) const;

  const Impl& m_;
  const ExactOptions& options_;
  std::vector<double> dist_;
  // Per pseudo-source: the fan angle (Impl::fan) pointing back along the
  // segment that set its distance; NaN where unknown (it emits everywhere).
  std::vector<double> back_ = std::vector<double>(m_.mesh.vertices.size(), kNan);
  // The queue orders small entries; the windows wait in slots of a pool
  // (reused once taken), so a queue step moves 16 bytes, not a whole window.
  Queue queue_{m_.queue_width};
  std::vector<Window> pool_;
  std::vector<std::uint32_t> free_;
  // Chunks never move once made: blocks of them, the last one in use.
  std::vector<std::unique_ptr<Chunk[]>> blocks_;
  std::size_t block_used_ = tuning::kExactChunkBlock;
  // Per edge: its first and last chunk, nullptr while it has no record.
  std::vector<Chunk*> first_ = std::vector<Chunk*>(m_.edge_half.size(), nullptr);
  std::vector<Chunk*> last_ = std::vector<Chunk*>(m_.edge_half.size(), nullptr);
};

// w's front and interval in its edge's frame (the twin's frame mirrors
// y, and x too when the twins run in opposite directions).
Front Run::canonical(const Window& w, Interval& span) const {
  const std::uint8_t frame = m_.frame[w.h];
  if (frame != Impl::kReversed) {
    span = Interval{w.b0, w.b1};
    return Front{w.sx, frame == Impl::kOwn ? w.sy : -w.sy, w.sigma};
  }
  const double len = m_.len[w.h];
  span = Interval{len - w.b1, len - w.b0};
  return Front{len - w.sx, -w.sy, w.sigma};
}

// w cut down to `span` (in its edge's frame).
Window Run::fromCanonical(const Window& w, Interval span) const {
  Window out = w;
  if (m_.frame[w.h] != Impl::kReversed) {
    out.b0 = span.lo;
    out.b1 = span.hi;
  } else {
    out.b0 = m_.len[w.h] - span.hi;
    out.b1 = m_.len[w.h] - span.lo;
  }
  out.key = w.sigma + segmentDistance(w.sx, w.sy, out.b0, out.b1);
  return out;
}

// Cuts `pieces` of front f by every record of `edge`; `most` bounds f over
// the pieces from above.
void Run::cutByEdge(const Front& f, double most, std::uint32_t edge, Pieces& pieces) const {
  for (const Chunk* c = first_[edge]; c != nullptr; c = c->next) {
    const Chunk& chunk = *c;
    double lo = pieces.item[0].lo, hi = pieces.item[pieces.count - 1].hi;
    if (chunk.least_all >= most || chunk.hi_all <= lo || chunk.lo_all >= hi) continue;
    for (std::uint32_t r = 0; r < chunk.count; ++r) {
      if (chunk.least[r] >= most) continue;  // nowhere shorter than f
      // Disjoint from what is left (most records are, at this point).
      if (chunk.b1[r] <= lo || chunk.b0[r] >= hi) continue;
      cutPieces(f, chunk.front[r], chunk.b0[r], chunk.b1[r], tuning::kExactPruneSlack, pieces);
      if (pieces.count == 0) return;
      lo = pieces.item[0].lo;
      hi = pieces.item[pieces.count - 1].hi;
    }
  }
}

// Appends a record to edge's.
void Run::record(std::uint32_t edge, const Front& f, Interval span, double least) {
  Chunk* c = last_[edge];
  if (c == nullptr || c->count == Chunk::kSize) {
    if (block_used_ == tuning::kExactChunkBlock) {
      blocks_.push_back(std::make_unique_for_overwrite<Chunk[]>(tuning::kExactChunkBlock));
      block_used_ = 0;
    }
    Chunk* fresh = &blocks_.back()[block_used_++];
    fresh->least_all = kInf;
    fresh->lo_all = kInf;
    fresh->hi_all = -kInf;
    fresh->count = 0;
    fresh->next = nullptr;
    (c == nullptr ? first_[edge] : c->next) = fresh;
    last_[edge] = c = fresh;
  }
  Chunk& chunk = *c;
  const std::uint32_t r = chunk.count++;
  chunk.least[r] = least;
  chunk.b0[r] = span.lo;
  chunk.b1[r] = span.hi;
  chunk.front[r] = f;
  chunk.least_all = std::min(chunk.least_all, least);
  chunk.lo_all = std::min(chunk.lo_all, span.lo);
  chunk.hi_all = std::max(chunk.hi_all, span.hi);
}

// The bytes the query holds. Every buffer only grows, so the value at the
// end of a run is its peak.
std::size_t Run::bytesNow() const {
  return queue_.bytes() + pool_.capacity() * sizeof(Window) +
         free_.capacity() * sizeof(std::uint32_t) + dist_.capacity() * sizeof(double) +
         back_.capacity() * sizeof(double) +
         blocks_.size() * tuning::kExactChunkBlock * sizeof(Chunk) +
         blocks_.capacity() * sizeof(blocks_[0]) +
         (first_.capacity() + last_.capacity()) * sizeof(Chunk*);
}

// Cuts a new window (at most `most` anywhere) by the windows its edge
// already has; records it and queues what is left (up to
// Pieces::kMaxPieces windows).
void Run::admit(const Window& w, double most) {
  Interval span{};
  const Front f = canonical(w, span);
  Pieces pieces;
  pieces.item[0] = span;
  pieces.count = 1;
  const std::uint32_t e = m_.edge[w.h];
  cutByEdge(f, most, e, pieces);
  if (pieces.count == 0) {
    ++stats.windows_pruned;
    return;
  }
  record(e, f, span, w.key);
  if (pieces.count == 1 && pieces.item[0].lo == span.lo && pieces.item[0].hi == span.hi) {
    ++stats.windows_created;
    push(w);
    return;
  }
  for (std::size_t i = 0; i < pieces.count; ++i) {
    ++stats.windows_created;
    push(fromCanonical(w, pieces.item[i]));
  }
}

void Run::push(const Window& w) {
  std::uint32_t slot;
  if (free_.empty()) {
    slot = static_cast<std::uint32_t>(pool_.size());
    pool_.push_back(w);
  } else {
    slot = free_.back();
    free_.pop_back();
    pool_[slot] = w;
  }
  queue_.push(w.key, slot);
  stats.peak_queue = std::max(stats.peak_queue, queue_.size());
}

void Run::relax(std::uint32_t v, double d, double back) {
  if (!(d < dist_[v])) return;
  dist_[v] = d;
  if (!m_.pseudo[v]) return;
  back_[v] = back;
  push(Window{d, 0, 0, 0, 0, d, kNone, v});
}

// relaxFrom where corner j (vertex v) is reached more quickly than before.
void Run::relaxCorner(const Layout& at, int j, std::uint32_t v, double d, Point2 s, double lo) {
  relax(v, d, m_.pseudo[v] ? backAngle(at, j, s, lo) : kNan);
}

// The fan angle at corner j of the laid-out face of the direction towards
// s. Layouts are counterclockwise, as fans are, so an angle measured from
// the corner's outgoing edge, taken in [lo, lo + 2π), adds to that edge's
// fan angle; a direction just outside the face's own corner maps onto its
// neighbours' in the fan, which the unfolding lays out beside it. A source
// on the line of the corner's edge, behind it, is ambiguous: NaN.
double Run::backAngle(const Layout& at, int j, Point2 s, double lo) const {
  const std::uint32_t g = 3 * at.face + static_cast<std::uint32_t>(j);
  const double base = m_.fan[g];
  if (std::isnan(base)) return kNan;
  const Point2 e = sub(at.corner[next3(j)], at.corner[j]);
  const Point2 u = sub(s, at.corner[j]);
  const double c = cross(e, u), d = dot(e, u);
  if (c == 0 && !(d > 0)) return kNan;
  double angle = std::atan2(c, d);
  if (angle < lo) angle += 2 * std::numbers::pi;
  return base + angle;
}

// Face h / 3 laid out in halfedge h's frame.
Layout Run::faceLayout(std::uint32_t h) const {
  Layout at{h / 3, {}};
  const int k = static_cast<int>(h % 3);
  at.corner[k] = Point2{0, 0};
  at.corner[next3(k)] = Point2{m_.len[h], 0};
  at.corner[prev3(k)] = m_.apex[h];
  return at;
}

// A child window on the far side of side k of the laid-out face: the part
// of that side between the fractions f0 and f1 of the way from corner k to
// corner k + 1, source s (a point in the layout's frame).
void Run::child(const Layout& at, int k, double f0, double f1, Point2 s, double sigma,
                std::uint32_t src) {
  const std::uint32_t side = 3 * at.face + static_cast<std::uint32_t>(k);
  const std::uint32_t t = m_.across[side];
  if (t == kNone) return;
  // t's frame: its tail is one end of side k, its head the other; the laid
  // out face is on the negative side. Layouts are counterclockwise, so the
  // face is left of side k run from corner k to corner k + 1.
  const bool same = m_.across_same[side] != 0;
  const int k1 = next3(k), k2 = prev3(k);
  const Point2 o = at.corner[same ? k : k1];
  const Point2 q = at.corner[same ? k1 : k];
  const Point2 w = at.corner[k2];
  const double len = m_.len[t];
  const double inv = 1 / len;
  const Point2 e{(q.x - o.x) * inv, (q.y - o.y) * inv};
  const Point2 n = same ? Point2{e.y, -e.x} : Point2{-e.y, e.x};
  const auto frame = [&](Point2 p) { return Point2{dot(sub(p, o), e), dot(sub(p, o), n)}; };
  const Point2 sf = frame(s);
  double b0 = (same ? f0 : 1 - f0) * len;
  double b1 = (same ? f1 : 1 - f1) * len;
  if (b0 > b1) std::swap(b0, b1);
  if (b1 - b0 <= tuning::kExactEdgeSlack * len && b0 > 0 && b1 < len) return;
  Window c{0, b0, b1, sf.x, std::min(sf.y, 0.0), sigma, t, src};
  c.key = sigma + segmentDistance(c.sx, c.sy, b0, b1);
  const Point2 wf = frame(w);
  // Its distances at its ends; f is convex along the edge, so the larger
  // bounds it everywhere.
  const double d0 = sigma + hypot2(b0 - c.sx, c.sy), d1 = sigma + hypot2(b1 - c.sx, c.sy);
  const std::uint32_t* v = m_.mesh.faces[at.face].data();
  if (prunable(c, v[same ? k : k1], v[same ? k1 : k], wf, v[k2], d0, d1)) {
    ++stats.windows_pruned;
    return;
  }
  admit(c, std::max(d0, d1));
}

// True when a vertex of the faces beside w's edge reaches every point of w
// by a shorter path: the vertex's distance plus the straight segment to the
// point (Xin & Wang 2009, Sec. 4.2). For the edge's ends the difference of
// the two distances is monotone along the edge, so one end decides; for the
// faces' third corners the bound takes the far end against w's least distance.
// d0 and d1: w's distances at b0 and b1.
bool Run::prunable(const Window& w, std::uint32_t tail, std::uint32_t head, Point2 other,
                   std::uint32_t other_vertex, double d0, double d1) const {
  const double len = m_.len[w.h];
  const double slack = tuning::kExactPruneSlack * std::max(d0, d1);
  if (dist_[tail] + w.b1 < d1 - slack) return true;
  if (dist_[head] + (len - w.b0) < d0 - slack) return true;
  const auto corner = [&](Point2 c, std::uint32_t v) {
    const double at = dist_[v];
    if (!(at < w.key - slack)) return false;  // most often unreached: no square roots
    const double far = std::max(hypot2(c.x - w.b0, c.y), hypot2(c.x - w.b1, c.y));
    return at + far < w.key - slack;
  };
  return corner(m_.apex[w.h], m_.opposite[w.h]) || corner(other, other_vertex);
}

void Run::propagate(const Window& w) {
  const std::uint32_t h = w.h;
  const double len = m_.len[h];
  const double edge_slack = tuning::kExactEdgeSlack * len;
  const double vertex_slack = tuning::kExactVertexSlack * len;
  const Point2 s{w.sx, w.sy};
  const Point2 a{0, 0}, b{len, 0}, c = m_.apex[h];
  const Layout at = faceLayout(h);
  const int k = static_cast<int>(h % 3);
  // A vertex reached through the slack keeps its arrival direction only
  // when the miss turns that direction by under half the cone's margin
  // (about miss / distance radians); else it emits everywhere.
  const double aim = 0.5 * tuning::kExactConeSlack;
  if (w.b0 <= vertex_slack) {
    const double to_a = norm(s);
    if (w.b0 <= aim * to_a) {
      relaxFrom(at, k, w.sigma + to_a, s);
    } else {
      relax(m_.from(h), w.sigma + to_a);
    }
  }
  if (w.b1 >= len - vertex_slack) {
    const double to_b = norm(sub(s, b));
    if (len - w.b1 <= aim * to_b) {
      // The source is below the edge: past the corner at b, counterclockwise.
      relaxFrom(at, next3(k), w.sigma + to_b, s, 0.0);
    } else {
      relax(m_.to(h), w.sigma + to_b);
    }
  }
  // A source on the edge's line sends its geodesics along the edge: they
  // reach its ends (above) and nothing in the face.
  if (!(w.sy < -edge_slack)) return;
  const double xs = w.sx + (c.x - w.sx) * (-w.sy) / (c.y - w.sy);  // the ray through c
  const double miss = std::max({w.b0 - xs, xs - w.b1, 0.0});
  if (miss == 0 || (miss <= vertex_slack && miss <= aim * hypot2(xs - w.sx, w.sy))) {
    relaxFrom(at, prev3(k), w.sigma + norm(sub(s, c)), s);
  } else if (miss <= vertex_slack) {
    relax(m_.third(h), w.sigma + norm(sub(s, c)));
  }
  if (w.b0 < xs) {  // rays left of c leave through side c -> a
    const double hi = std::min(w.b1, xs);
    // Side k + 2 runs from c to a.
    const double f0 = 1 - hit(s, w.b0, a, c);
    const double f1 = hi >= xs ? 0.0 : 1 - hit(s, hi, a, c);
    child(at, prev3(k), f0, f1, s, w.sigma, w.src);
  }
  if (w.b1 > xs) {  // rays right of c leave through side b -> c
    const double lo = std::max(w.b0, xs);
    // Side k + 1 runs from b to c.
    const double f0 = lo <= xs ? 1.0 : 1 - hit(s, lo, c, b);
    const double f1 = 1 - hit(s, w.b1, c, b);
    child(at, next3(k), f0, f1, s, w.sigma, w.src);
  }
}

// Windows on the edges opposite v, one per face around it, plus v's
// neighbours along the edges (reached even past a boundary). A geodesic
// through a saddle turns by at least π on either side (Mitchell et al.
// 1987, Lemma 3.4): one arriving from direction `back` goes on only into
// the cone [back + π, back + total - π] of the fan; any other direction has
// a shorter path around v, which the windows passing beside v carry. So a
// saddle whose arrival is known emits into that cone (widened by
// tuning::kExactConeSlack) only; other pseudo-sources emit everywhere.
void Run::emitFromVertex(std::uint32_t v, double sigma) {
  ++stats.pseudo_sources;
  const double total = m_.cone_total[v];
  const double back = back_[v];
  const bool cone = !std::isnan(total) && !std::isnan(back);
  const double width = total - 2 * std::numbers::pi + 2 * tuning::kExactConeSlack;
  double start = 0;
  if (cone) {
    start = std::fmod(back + std::numbers::pi - tuning::kExactConeSlack, total);
    if (start < 0) start += total;
  }
  for (std::uint32_t i = m_.opp_start[v]; i < m_.opp_start[v + 1]; ++i) {
    const std::uint32_t h = m_.opp[i];
    const Layout at = faceLayout(h);
    const int k = static_cast<int>(h % 3);
    const Point2 apex = m_.apex[h];
    relaxFrom(at, k, sigma + m_.len[Impl::prev(h)], apex);
    relaxFrom(at, next3(k), sigma + m_.len[Impl::next(h)], apex);
    if (m_.flat_face[h / 3]) continue;
    if (!cone || width >= total) {
      child(at, k, 0.0, 1.0, apex, sigma, v);
      continue;
    }
    // The face's corner at v spans [lo, lo + angle] of the fan; the cone
    // meets it in up to two pieces (it may wrap past the fan's origin).
    const std::uint32_t g = Impl::prev(h);
    const double lo = m_.fan[g];
    const double corner = m_.corner[g];
    for (int turn = -1; turn <= 1; ++turn) {
      const double c0 = start + turn * total;
      const double from = std::max(lo, c0), to = std::min(lo + corner, c0 + width);
      if (from < to) emitCone(at, k, from - lo, to - lo, corner, sigma, v);
    }
  }
}

// The window from v (the apex of side k of the laid-out face) through the
// part of side k seen between the angles [from, to] counterclockwise from
// the direction of side k's tail (0 to `corner`, the face's angle at v).
void Run::emitCone(const Layout& at, int k, double from, double to, double corner, double sigma,
                   std::uint32_t v) {
  const Point2 c = at.corner[prev3(k)];
  const Point2 a = at.corner[k], b = at.corner[next3(k)];
  const Point2 d = sub(a, c);
  // The fraction of side k from a to b that the direction t meets.
  const auto onSide = [&](double t) {
    if (t <= 0) return 0.0;
    if (t >= corner) return 1.0;
    const double cs = std::cos(t), sn = std::sin(t);
    const Point2 r{d.x * cs - d.y * sn, d.x * sn + d.y * cs};
    // Side k lies on the x axis of this layout (the frame of halfedge 3f+k),
    // from a at 0 to b.
    const double x = r.y < 0 ? c.x - c.y * r.x / r.y : (t < 0.5 * corner ? a.x : b.x);
    return std::clamp(x, a.x, b.x) / b.x;
  };
  child(at, k, onSide(from), onSide(to), c, sigma, v);
}

// Windows from a point p of the laid-out face through its sides, all but the
// side opposite corner `skip_corner` (kNone: all three).
void Run::emitFromPoint(const Layout& at, Point2 p, std::uint32_t skip_corner) {
  for (int k = 0; k < 3; ++k) {
    relaxFrom(at, k, norm(sub(at.corner[k], p)), p);
    if (static_cast<std::uint32_t>(prev3(k)) == skip_corner) continue;
    child(at, k, 0.0, 1.0, p, 0.0, kNone);
  }
}

void Run::addSource(const Source& src) {
  if (src.kind == Source::Kind::kVertex) {
    if (dist_[src.vertex] == 0) return;
    dist_[src.vertex] = 0;
    push(Window{0, 0, 0, 0, 0, 0, kNone, src.vertex});
    return;
  }
  const auto& bw = src.point.bary;
  const double sum = bw[0] + bw[1] + bw[2];
  std::array<double, 3> w{bw[0] / sum, bw[1] / sum, bw[2] / sum};
  const std::uint32_t f = src.point.face;
  for (int i = 0; i < 3; ++i) {
    if (w[i] >= 1 - tuning::kExactEdgeSlack) {
      addSource(Source::atVertex(m_.mesh.faces[f][i]));
      return;
    }
  }
  const Layout at = faceLayout(3 * f);
  if (m_.flat_face[f]) {  // no frame to unfold in: its corners only
    for (int i = 0; i < 3; ++i) {
      const Vec3& q = m_.mesh.vertices[m_.mesh.faces[f][i]];
      double d = 0;
      for (int j = 0; j < 3; ++j) {
        double pj = 0;
        for (int c = 0; c < 3; ++c) pj += w[c] * m_.mesh.vertices[m_.mesh.faces[f][c]][j];
        d += (pj - q[j]) * (pj - q[j]);
      }
      relax(m_.mesh.faces[f][i], std::sqrt(d));
    }
    return;
  }
  Point2 p{0, 0};
  for (int i = 0; i < 3; ++i) {
    p.x += w[i] * at.corner[i].x;
    p.y += w[i] * at.corner[i].y;
  }
  std::uint32_t on_side = kNone;  // the corner whose weight is zero: p is on the side opposite
  for (int i = 0; i < 3; ++i) {
    if (w[i] <= tuning::kExactEdgeSlack) on_side = static_cast<std::uint32_t>(i);
  }
  emitFromPoint(at, p, on_side);
  if (on_side == kNone) return;
  // p is on side k (opposite corner on_side): it sends windows through the
  // face across that side as well.
  const int k = static_cast<int>((on_side + 1) % 3);
  const std::uint32_t side = 3 * f + static_cast<std::uint32_t>(k);
  const std::uint32_t t = m_.twin[side];
  if (t == kNone || m_.flat_face[t / 3]) return;
  const double along = w[next3(k)] / (w[k] + w[next3(k)]);  // from corner k
  const double x = m_.from(t) == m_.from(side) ? along * m_.len[t] : (1 - along) * m_.len[t];
  emitFromPoint(faceLayout(t), Point2{x, 0}, (t % 3 + 2) % 3);
}

void Run::run() {
  std::size_t events = 0;
  if (options_.poll) options_.poll();
  while (!queue_.empty()) {
    if (++events % tuning::kExactPollEvents == 0 && options_.poll) options_.poll();
    const std::uint32_t slot = queue_.pop();
    // The next window is most often the one now on top: fetch it while this
    // one propagates.
    if (const std::uint32_t* next = queue_.peek()) __builtin_prefetch(&pool_[*next]);
    const Window w = pool_[slot];
    free_.push_back(slot);
    if (w.h == kNone) {
      // A vertex's distance is final when it leaves the queue (every key
      // left is at least as large); a later event of it replaced this one.
      if (dist_[w.src] == w.key) emitFromVertex(w.src, w.key);
      continue;
    }
    // Obsolete: its pseudo-source was reached more quickly since.
    if (w.src != kNone && dist_[w.src] < w.sigma) continue;
    // Not tested again against the vertices and the edge's newer windows:
    // that drops under 2% of the windows on the test meshes and costs a
    // fifth of the run.
    ++stats.windows_propagated;
    propagate(w);
  }
  stats.peak_bytes = bytesNow();
}

}  // namespace

std::vector<double> propagate(const ExactGeodesics::Impl& impl, std::span<const Source> sources,
                              const ExactOptions& options, ExactStats* stats) {
  const auto start = std::chrono::steady_clock::now();
  Run run(impl, options);
  for (const Source& s : sources) run.addSource(s);
  run.run();
  if (stats != nullptr) {
    *stats = run.stats;
    stats->total_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  }
  return run.take();
}

}  // namespace heatgeo::core::exact
