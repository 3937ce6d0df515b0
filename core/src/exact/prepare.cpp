// ExactGeodesics' preparation: twins, edge lengths, planar layouts, and the
// pseudo-source flags; the source checks and accessors.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "exact/exact_impl.h"
#include "heatgeo/error.h"
#include "heatgeo/topology.h"
#include "tuning.h"

namespace heatgeo::core {
namespace exact {
namespace {

double distance3(const Vec3& p, const Vec3& q) {
  const double dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

// Pairs the two halfedges of every edge with exactly two faces; an edge of
// one face or of three and more keeps kNone (a boundary for the windows).
void pairTwins(const Mesh& mesh, ExactGeodesics::Impl& impl) {
  const SortedHalfedges sorted = sortedHalfedges(mesh.faces);
  impl.twin.assign(mesh.faces.size() * 3, kNone);
  const std::size_t n = sorted.keys.size();
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i + 1;
    while (j < n && sorted.keys[j] == sorted.keys[i]) ++j;
    if (j - i == 2) {
      impl.twin[sorted.slots[i]] = sorted.slots[i + 1];
      impl.twin[sorted.slots[i + 1]] = sorted.slots[i];
    }
    i = j;
  }
  impl.edge.assign(impl.twin.size(), kNone);
  impl.edge_half.clear();
  for (std::uint32_t h = 0; h < impl.twin.size(); ++h) {
    if (impl.edge[h] != kNone) continue;
    impl.edge[h] = static_cast<std::uint32_t>(impl.edge_half.size());
    if (impl.twin[h] != kNone) impl.edge[impl.twin[h]] = impl.edge[h];
    impl.edge_half.push_back(h);
  }
  impl.frame.assign(impl.twin.size(), ExactGeodesics::Impl::kOwn);
  impl.across_same.assign(impl.twin.size(), 0);
  for (std::uint32_t h = 0; h < impl.twin.size(); ++h) {
    const std::uint32_t t = impl.twin[h];
    if (t != kNone && impl.from(t) == impl.from(h)) impl.across_same[h] = 1;
  }
  for (std::uint32_t h = 0; h < impl.twin.size(); ++h) {
    const std::uint32_t h0 = impl.edge_half[impl.edge[h]];
    if (h0 == h) continue;
    impl.frame[h] = impl.from(h0) == impl.from(h) ? ExactGeodesics::Impl::kMirrored
                                                  : ExactGeodesics::Impl::kReversed;
  }
}

void layOut(const Mesh& mesh, ExactGeodesics::Impl& impl) {
  const std::size_t nh = mesh.faces.size() * 3;
  impl.len.resize(nh);
  impl.apex.resize(nh);
  impl.flat_face.assign(mesh.faces.size(), 0);
  for (std::uint32_t h = 0; h < nh; ++h) {
    impl.len[h] = distance3(mesh.vertices[impl.from(h)], mesh.vertices[impl.to(h)]);
  }
  for (std::uint32_t h = 0; h < nh; ++h) {
    const double l = impl.len[h];
    const double la = impl.len[ExactGeodesics::Impl::prev(h)];  // third -> tail
    const double lb = impl.len[ExactGeodesics::Impl::next(h)];  // head -> third
    const double x = (l * l + la * la - lb * lb) / (2 * l);
    const double y = std::sqrt(std::max(0.0, la * la - x * x));
    impl.apex[h] = Point2{x, y};
    const double longest = std::max({l, la, lb});
    if (!(y > tuning::kExactFlatFace * longest)) impl.flat_face[h / 3] = 1;
  }
  impl.opposite.resize(nh);
  for (std::uint32_t h = 0; h < nh; ++h) impl.opposite[h] = impl.third(h);
  impl.across.assign(nh, kNone);
  for (std::uint32_t h = 0; h < nh; ++h) {
    const std::uint32_t t = impl.twin[h];
    if (t != kNone && !impl.flat_face[t / 3]) impl.across[h] = t;
  }
}

void flagPseudoSources(const Mesh& mesh, ExactGeodesics::Impl& impl) {
  const std::size_t nv = mesh.vertices.size();
  std::vector<double> angle(nv, 0.0);
  impl.pseudo.assign(nv, 0);
  impl.opp_start.assign(nv + 1, 0);
  impl.corner.resize(impl.twin.size());
  for (std::uint32_t h = 0; h < impl.twin.size(); ++h) {
    const std::uint32_t v = impl.from(h);
    impl.corner[h] = std::atan2(impl.apex[h].y, impl.apex[h].x);
    angle[v] += impl.corner[h];
    if (impl.twin[h] == kNone) {
      impl.pseudo[v] = 1;
      impl.pseudo[impl.to(h)] = 1;
    }
    if (impl.flat_face[h / 3]) impl.pseudo[v] = 1;
    ++impl.opp_start[impl.third(h) + 1];
  }
  // Saddles: geodesics bend around them (Mitchell et al. 1987, Lemma 3.4).
  const double flat = 2 * std::numbers::pi * (1 + tuning::kExactFlatVertex);
  for (std::size_t v = 0; v < nv; ++v) {
    if (angle[v] > flat) impl.pseudo[v] = 1;
  }
  for (std::size_t v = 0; v < nv; ++v) impl.opp_start[v + 1] += impl.opp_start[v];
  impl.opp.resize(impl.twin.size());
  std::vector<std::uint32_t> fill(impl.opp_start.begin(), impl.opp_start.end() - 1);
  for (std::uint32_t h = 0; h < impl.twin.size(); ++h) impl.opp[fill[impl.third(h)]++] = h;
}

// Walks the fan of every interior saddle counterclockwise (halfedge g out of
// v, then the twin of the face's edge back into v) and numbers its
// directions by angle. A vertex whose walk does not close over all its faces
// (a boundary, a nonmanifold fan, a twin running the same way) keeps NaN.
void buildFans(ExactGeodesics::Impl& impl) {
  const std::size_t nv = impl.pseudo.size();
  impl.cone_total.assign(nv, std::numeric_limits<double>::quiet_NaN());
  impl.fan.assign(impl.twin.size(), std::numeric_limits<double>::quiet_NaN());
  std::vector<std::uint8_t> blocked(nv, 0);
  for (std::uint32_t h = 0; h < impl.twin.size(); ++h) {
    if (impl.twin[h] == kNone || impl.flat_face[h / 3]) {
      blocked[impl.from(h)] = 1;
      blocked[impl.to(h)] = 1;
    }
  }
  for (std::uint32_t v = 0; v < nv; ++v) {
    if (!impl.pseudo[v] || blocked[v] || impl.opp_start[v] == impl.opp_start[v + 1]) continue;
    const std::uint32_t degree = impl.opp_start[v + 1] - impl.opp_start[v];
    const std::uint32_t start = ExactGeodesics::Impl::prev(impl.opp[impl.opp_start[v]]);
    std::uint32_t g = start;
    double around = 0;
    std::uint32_t steps = 0;
    bool closed = false;
    while (steps < degree) {
      impl.fan[g] = around;
      around += impl.corner[g];
      ++steps;
      const std::uint32_t t = impl.twin[ExactGeodesics::Impl::prev(g)];
      if (t == kNone || impl.from(t) != v) break;
      if (t == start) {
        closed = true;
        break;
      }
      g = t;
    }
    if (closed && steps == degree) {
      impl.cone_total[v] = around;
    } else {
      for (std::uint32_t i = impl.opp_start[v]; i < impl.opp_start[v + 1]; ++i) {
        impl.fan[ExactGeodesics::Impl::prev(impl.opp[i])] =
            std::numeric_limits<double>::quiet_NaN();
      }
    }
  }
}

// A fraction of the mean edge length, but at least the longest edge over
// tuning::kExactQueueSpan: the keys waiting in a query's queue lie within a
// few edge lengths of the least (a window's children and the vertices it
// reaches are at most about two edge lengths farther), so the buckets that
// span them are bounded whatever the mesh's edge lengths.
double queueWidth(const ExactGeodesics::Impl& impl) {
  double total = 0, longest = 0;
  for (const std::uint32_t h : impl.edge_half) {
    total += impl.len[h];
    longest = std::max(longest, impl.len[h]);
  }
  const double mean = total / static_cast<double>(std::max<std::size_t>(impl.edge_half.size(), 1));
  const double width = std::max(mean * tuning::kExactQueueWidth,
                                longest / static_cast<double>(tuning::kExactQueueSpan));
  return width > 0 && std::isfinite(width) ? width : 1.0;
}

}  // namespace

void prepare(const Mesh& mesh, ExactGeodesics::Impl& impl) {
  validateMesh(mesh);
  impl.mesh = mesh;
  pairTwins(mesh, impl);
  layOut(mesh, impl);
  flagPseudoSources(mesh, impl);
  buildFans(impl);
  impl.queue_width = queueWidth(impl);
}

}  // namespace exact

ExactGeodesics::ExactGeodesics(const Mesh& mesh) : impl_(std::make_unique<Impl>()) {
  exact::prepare(mesh, *impl_);
}

ExactGeodesics::~ExactGeodesics() = default;

std::size_t ExactGeodesics::numVertices() const {
  return impl_->mesh.vertices.size();
}
std::size_t ExactGeodesics::numFaces() const {
  return impl_->mesh.faces.size();
}

std::size_t ExactGeodesics::bytesHeld() const {
  const Impl& m = *impl_;
  return m.mesh.vertices.capacity() * sizeof(Vec3) + m.mesh.faces.capacity() * sizeof(Triangle) +
         m.twin.capacity() * 4 + m.across.capacity() * 4 + m.opposite.capacity() * 4 +
         m.across_same.capacity() + m.edge.capacity() * 4 + m.edge_half.capacity() * 4 +
         m.len.capacity() * 8 + m.corner.capacity() * 8 +
         m.apex.capacity() * sizeof(exact::Point2) + m.pseudo.capacity() + m.flat_face.capacity() +
         m.frame.capacity() + m.opp_start.capacity() * 4 + m.opp.capacity() * 4 +
         m.cone_total.capacity() * 8 + m.fan.capacity() * 8 + sizeof(Impl);
}

void ExactGeodesics::checkSources(std::span<const Source> sources) const {
  if (sources.empty()) throw Error(ErrorCode::kInvalidInput, "source set is empty");
  const std::size_t nv = numVertices(), nf = numFaces();
  for (std::size_t s = 0; s < sources.size(); ++s) {
    const Source& src = sources[s];
    const std::string which = "source " + std::to_string(s) + ": ";
    if (src.kind == Source::Kind::kVertex) {
      if (src.vertex >= nv) {
        throw Error(ErrorCode::kOutOfRange, which + "vertex " + std::to_string(src.vertex) +
                                                " is out of range (" + std::to_string(nv) +
                                                " vertices)");
      }
      continue;
    }
    if (src.point.face >= nf) {
      throw Error(ErrorCode::kOutOfRange, which + "face " + std::to_string(src.point.face) +
                                              " is out of range (" + std::to_string(nf) +
                                              " faces)");
    }
    double sum = 0;
    for (double b : src.point.bary) {
      if (!std::isfinite(b) || b < 0) {
        throw Error(ErrorCode::kInvalidInput,
                    which + "barycentric weights must be finite and nonnegative");
      }
      sum += b;
    }
    if (!(sum > 0))
      throw Error(ErrorCode::kInvalidInput, which + "barycentric weights sum to zero");
  }
}

std::vector<double> ExactGeodesics::distance(std::span<const Source> sources,
                                             const ExactOptions& options, ExactStats* stats) const {
  checkSources(sources);
  return exact::propagate(*impl_, sources, options, stats);
}

}  // namespace heatgeo::core
