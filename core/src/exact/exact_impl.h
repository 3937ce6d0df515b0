// The prepared state of ExactGeodesics (heatgeo/exact_geodesics.h): a
// halfedge structure with each triangle's planar layout, and the vertex
// flags that decide which vertices become pseudo-sources.
//
// Halfedge 3f + k runs from corner k to corner k + 1 of face f. Its frame
// puts its tail at (0, 0), its head at (len, 0) and the face's third corner
// at apex = (x, y), y > 0: a window on halfedge h lives on that edge, has
// its (unfolded) source at y <= 0 and propagates into face(h). Frames use
// edge lengths only, so they do not depend on the faces' orientation.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "heatgeo/exact_geodesics.h"
#include "heatgeo/mesh.h"

namespace heatgeo::core::exact {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Point2 {
  double x = 0, y = 0;
};

// k + 1 and k + 2 modulo 3 for a corner k of a face, without a division.
template <class T>
constexpr T next3(T k) {
  return k == 2 ? 0 : k + 1;
}
template <class T>
constexpr T prev3(T k) {
  return k == 0 ? 2 : k - 1;
}

}  // namespace heatgeo::core::exact

namespace heatgeo::core {

struct ExactGeodesics::Impl {
  Mesh mesh;
  std::vector<std::uint32_t> twin;  // per halfedge: the other face's halfedge, or kNone
  // Per halfedge: its twin when windows may enter the twin's face (it is
  // not flat), else kNone; and whether the two run the same way.
  std::vector<std::uint32_t> across;
  std::vector<std::uint8_t> across_same;
  std::vector<std::uint32_t> edge;       // per halfedge: its edge (twins share one)
  std::vector<std::uint32_t> edge_half;  // per edge: the halfedge whose frame it is kept in
  // Per halfedge: its frame against its edge's (edge_half's): the same, the
  // y axis mirrored (a twin running the same way), or both axes reversed.
  static constexpr std::uint8_t kOwn = 0, kMirrored = 1, kReversed = 2;
  std::vector<std::uint8_t> frame;
  std::vector<double> len;              // per halfedge
  std::vector<exact::Point2> apex;      // per halfedge: the third corner in its frame
  std::vector<std::uint32_t> opposite;  // per halfedge: the third corner's vertex, third(h)
  std::vector<double> corner;           // per halfedge: the face's angle at its tail
  std::vector<std::uint8_t> pseudo;     // per vertex: saddle, boundary or degenerate-face vertex
  std::vector<std::uint8_t> flat_face;  // per face: zero area, windows do not enter
  // Per vertex, the halfedges opposite it (one per incident face), CSR.
  std::vector<std::uint32_t> opp_start;
  std::vector<std::uint32_t> opp;
  // Interior saddles whose faces form one consistently oriented fan: their
  // angle sum, NaN for every other vertex (which emits in all directions).
  std::vector<double> cone_total;
  // Per halfedge out of such a saddle: the angle of its direction around
  // the saddle, counterclockwise from one of its edges; NaN elsewhere.
  std::vector<double> fan;
  // The span of keys a bucket of a query's window queue holds (queue.h).
  double queue_width = 1;

  std::uint32_t from(std::uint32_t h) const { return mesh.faces[h / 3][h % 3]; }
  std::uint32_t to(std::uint32_t h) const { return mesh.faces[h / 3][exact::next3(h % 3)]; }
  std::uint32_t third(std::uint32_t h) const { return mesh.faces[h / 3][exact::prev3(h % 3)]; }
  static std::uint32_t next(std::uint32_t h) { return h % 3 == 2 ? h - 2 : h + 1; }
  static std::uint32_t prev(std::uint32_t h) { return h % 3 == 0 ? h + 2 : h - 1; }
};

namespace exact {
// Builds the prepared state (prepare.cpp).
void prepare(const Mesh& mesh, ExactGeodesics::Impl& impl);
// One query (propagate.cpp); sources already checked.
std::vector<double> propagate(const ExactGeodesics::Impl& impl, std::span<const Source> sources,
                              const ExactOptions& options, ExactStats* stats);
}  // namespace exact

}  // namespace heatgeo::core
