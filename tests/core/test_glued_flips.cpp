// The flips' halfedge bookkeeping on a glued triangulation (internal:
// core/src/intrinsic_halfedges.h): after any flip every glued halfedge's
// twin is glued back to it and runs between the same two vertices the other
// way, as the operators' sparsity pattern and later flips assume.
#include <gtest/gtest.h>

#include <cmath>

#include "heatgeo/operators.h"
#include "intrinsic_halfedges.h"

namespace heatgeo::core {
namespace {

void expectConsistentTwins(const detail::Halfedges& he) {
  for (std::size_t h = 0; h < he.tail.size(); ++h) {
    if (he.twin[h] < 0) continue;
    const auto t = static_cast<std::size_t>(he.twin[h]);
    EXPECT_EQ(he.twin[t], static_cast<std::int64_t>(h)) << h;
    EXPECT_EQ(he.tail[t], he.head(h)) << h;
    EXPECT_EQ(he.head(t), he.tail[h]) << h;
  }
}

// One obtuse triangle's tufted cover (front (0, 1, 2), back (0, 2, 1), each
// side glued front to back, 120° at vertex 2): the long side's loop flip
// moves the two short sides, which are glued to each other.
TEST(GluedFlips, LoopFlipKeepsTheMovedSidesGlued) {
  const double r3 = std::sqrt(3.0);
  EdgeLengths lengths;
  lengths.lengths = {{1, 1, r3}, {1, r3, 1}};  // opposite each corner
  detail::Halfedges he = detail::unglued({{0, 1, 2}, {0, 2, 1}}, lengths);
  for (auto [a, b] : {std::pair{0, 5}, {1, 4}, {2, 3}}) {
    he.twin[static_cast<std::size_t>(a)] = b;
    he.twin[static_cast<std::size_t>(b)] = a;
  }
  expectConsistentTwins(he);
  std::size_t flips = 0;
  detail::flipAll(he, flips, /*allow_loops=*/true);
  EXPECT_EQ(flips, 1u);
  expectConsistentTwins(he);
}

}  // namespace
}  // namespace heatgeo::core
