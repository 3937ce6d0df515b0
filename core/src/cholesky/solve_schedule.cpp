#include "solve_schedule.h"

#include <algorithm>
#include <cstddef>

#include "tuning.h"

namespace heatgeo::core::detail {
namespace {

using tuning::kParallelSolveMaxSpan;
using tuning::kParallelSolveMinEntries;
using tuning::kScheduleMaxSplits;
using tuning::kScheduleMaxTopShare;

// The elimination tree of the supernodes, with each supernode's work
// (entries read by a solve step) and its subtree's.
struct Tree {
  std::vector<int> first;  // each subtree is the supernodes [first[s], s]
  std::vector<double> work, subtree;
  std::vector<std::vector<int>> children;
  std::vector<int> roots;
  double total = 0;
};

// None unless the tree is postordered (every subtree contiguous).
std::optional<Tree> treeOf(const cholmod_factor* f, const std::vector<int>& parent) {
  const auto nsuper = static_cast<int>(f->nsuper);
  const int* super = static_cast<const int*>(f->super);
  const int* pi = static_cast<const int*>(f->pi);
  const std::size_t size = parent.size();
  Tree tree;
  tree.first.resize(size);
  tree.work.resize(size);
  tree.subtree.resize(size);
  tree.children.resize(size);
  std::vector<int> count(size, 1);
  for (int sn = 0; sn < nsuper; ++sn) {
    const int nscol = super[sn + 1] - super[sn], nsrow = pi[sn + 1] - pi[sn];
    tree.work[static_cast<std::size_t>(sn)] = static_cast<double>(nscol) * nsrow;
    tree.total += tree.work[static_cast<std::size_t>(sn)];
    tree.first[static_cast<std::size_t>(sn)] = sn;
  }
  for (int sn = 0; sn < nsuper; ++sn) {
    const auto s = static_cast<std::size_t>(sn);
    tree.subtree[s] += tree.work[s];
    const int p = parent[s];
    if (p < 0) {
      tree.roots.push_back(sn);
      continue;
    }
    if (p <= sn) return std::nullopt;  // not postordered: no contiguous subtrees
    const auto ps = static_cast<std::size_t>(p);
    tree.subtree[ps] += tree.subtree[s];
    tree.first[ps] = std::min(tree.first[ps], tree.first[s]);
    count[ps] += count[s];
    tree.children[ps].push_back(sn);
  }
  for (int sn = 0; sn < nsuper; ++sn) {  // every subtree is [first, root]
    const auto s = static_cast<std::size_t>(sn);
    if (count[s] != sn - tree.first[s] + 1) return std::nullopt;
  }
  return tree;
}

// The parts of a split: each part's subtrees and its work.
struct Split {
  std::vector<SolveSchedule::Ranges> parts;
  std::vector<double> load;
  std::vector<int> top;
};

// Subtrees are split off from the top while that shortens the longest
// part's share plus the top; the best split found is kept, or none if even
// that leaves more than kParallelSolveMaxSpan of the work on one thread.
std::optional<Split> bestSplit(const Tree& tree, unsigned threads) {
  std::vector<int> tasks = tree.roots, top;
  double top_work = 0;
  double best = tree.total;
  Split best_split;
  for (int step = 0; step < kScheduleMaxSplits && !tasks.empty(); ++step) {
    // Longest-processing-time assignment of the current subtrees.
    std::sort(tasks.begin(), tasks.end(), [&](int a, int b) {
      return tree.subtree[static_cast<std::size_t>(a)] > tree.subtree[static_cast<std::size_t>(b)];
    });
    Split split;
    split.parts.resize(threads);
    split.load.assign(threads, 0.0);
    for (int t : tasks) {
      const auto side = static_cast<std::size_t>(
          std::min_element(split.load.begin(), split.load.end()) - split.load.begin());
      split.load[side] += tree.subtree[static_cast<std::size_t>(t)];
      split.parts[side].emplace_back(tree.first[static_cast<std::size_t>(t)], t);
    }
    const double span = *std::max_element(split.load.begin(), split.load.end()) + top_work;
    if (span < best) {
      best = span;
      split.top = top;
      best_split = std::move(split);
    }
    // Split the largest subtree: its root joins the top.
    const int t = tasks.front();
    tasks.erase(tasks.begin());
    top.push_back(t);
    top_work += tree.work[static_cast<std::size_t>(t)];
    for (int c : tree.children[static_cast<std::size_t>(t)]) tasks.push_back(c);
    if (top_work > kScheduleMaxTopShare * tree.total) break;
  }
  if (best > kParallelSolveMaxSpan * tree.total) return std::nullopt;
  return best_split;
}

// The parts dealt to t threads, largest first, each to the thread with the
// least work so far; each thread's ranges ascending.
std::vector<SolveSchedule::Ranges> dealParts(const Split& split, unsigned t) {
  std::vector<std::size_t> order(split.parts.size());
  for (std::size_t p = 0; p < order.size(); ++p) order[p] = p;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return split.load[a] > split.load[b]; });
  std::vector<SolveSchedule::Ranges> ranges(t);
  std::vector<double> load(t, 0.0);
  for (std::size_t p : order) {
    const auto thread =
        static_cast<std::size_t>(std::min_element(load.begin(), load.end()) - load.begin());
    load[thread] += split.load[p];
    ranges[thread].insert(ranges[thread].end(), split.parts[p].begin(), split.parts[p].end());
  }
  for (auto& r : ranges) std::sort(r.begin(), r.end());
  return ranges;
}

}  // namespace

std::optional<SolveSchedule> buildSchedule(const cholmod_factor* f, const std::vector<int>& parent,
                                           unsigned threads) {
  if (threads < 2) return std::nullopt;
  const std::optional<Tree> tree = treeOf(f, parent);
  if (!tree || tree->total < kParallelSolveMinEntries) return std::nullopt;
  std::optional<Split> split = bestSplit(*tree, threads);
  if (!split) return std::nullopt;
  // Parts left empty (fewer subtrees than threads) are dropped.
  Split kept;
  kept.top = std::move(split->top);
  for (std::size_t p = 0; p < split->parts.size(); ++p) {
    if (split->parts[p].empty()) continue;
    kept.parts.push_back(std::move(split->parts[p]));
    kept.load.push_back(split->load[p]);
  }
  if (kept.parts.size() < 2) return std::nullopt;
  for (auto& r : kept.parts) std::sort(r.begin(), r.end());
  SolveSchedule schedule;
  for (auto t = 2u; t < kept.parts.size(); ++t) schedule.by_threads.push_back(dealParts(kept, t));
  schedule.by_threads.push_back(kept.parts);
  schedule.top = std::move(kept.top);
  std::sort(schedule.top.begin(), schedule.top.end());
  return schedule;
}

}  // namespace heatgeo::core::detail
