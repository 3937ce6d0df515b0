// How a supernodal solve is split over threads. The supernodes are in
// postorder (CHOLMOD postorders the tree), so every subtree is a contiguous
// range of supernodes, and of columns. The schedule holds P parts (P at most
// the thread count it was built for), each a set of disjoint subtrees, and
// `top`, the rest: all of them ancestors of those subtrees.
//
// Forward, the parts run at once, each thread in y on its own subtrees'
// rows; the updates of top rows (which several parts update) go, for every
// thread but the first, into a private buffer, summed into y afterwards;
// then `top` runs in order. Backward, `top` runs first, then the parts at
// once, each reading only rows of ancestors (final by then) and writing only
// its own rows. A solve on t < P threads gives each thread several parts
// (see SolveSchedule::ranges). Evidence: docs/performance-factor.md#solve-schedule.
#pragma once

#include <cholmod.h>

#include <optional>
#include <utility>
#include <vector>

namespace heatgeo::core::detail {

struct SolveSchedule {
  // A thread's subtrees, as [first, last] supernode ranges, ascending.
  using Ranges = std::vector<std::pair<int, int>>;
  // by_threads[t - 2] (2 <= t <= parts()): thread i's ranges at index i for
  // a solve on t threads; by_threads.back() holds one part per thread.
  std::vector<std::vector<Ranges>> by_threads;
  std::vector<int> top;  // ascending

  unsigned parts() const { return static_cast<unsigned>(by_threads.size()) + 1; }
  // The threads a solve that may use `threads` runs on: at most parts().
  unsigned threadsFor(unsigned threads) const { return threads < parts() ? threads : parts(); }
  // Each thread's ranges for a solve on t threads (2 <= t <= parts()).
  const std::vector<Ranges>& ranges(unsigned t) const { return by_threads[t - 2]; }
};

// A schedule for up to `threads` threads over the tree given by `parent`
// (supernodeParents), or none when the factor is too small for more threads
// to pay for themselves, the split is poor, or `threads` < 2.
std::optional<SolveSchedule> buildSchedule(const cholmod_factor* f, const std::vector<int>& parent,
                                           unsigned threads);

}  // namespace heatgeo::core::detail
