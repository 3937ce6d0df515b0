// Congruent copies of a face merged into one for the field step (see
// mergeCongruentFaces in solver_impl.h).
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "heat/solver_impl.h"

namespace heatgeo::core::heat {

namespace {

// A face as its corners in increasing order and the lengths of the edges
// (v0 v1), (v1 v2), (v0 v2): equal keys, congruent faces on the same
// vertices, whose gradient frames differ only by a rigid motion.
struct FaceKey {
  std::uint32_t v1, v2;
  double l01, l12, l02;
  bool operator==(const FaceKey&) const = default;
};

FaceKey keyOf(const Triangle& t, const std::array<double, 3>& opposite, std::uint32_t& v0) {
  // opposite[k]: the edge between corners k+1 and k+2, so the edge between
  // two vertices is opposite the third.
  std::array<int, 3> c{0, 1, 2};
  std::sort(c.begin(), c.end(), [&](int a, int b) { return t[a] < t[b]; });
  v0 = t[c[0]];
  return {t[c[1]], t[c[2]], opposite[c[2]], opposite[c[0]], opposite[c[1]]};
}

}  // namespace

std::size_t mergeCongruentFaces(const EdgeLengths& lengths, std::size_t n,
                                std::vector<Triangle>& faces,
                                std::vector<HeatSolver::Impl::FaceFrame>& frames) {
  const std::size_t nf = faces.size();
  // Faces bucketed by their lowest corner (a counting sort), so that copies
  // meet within a bucket of a few dozen faces.
  std::vector<std::uint32_t> start(n + 1, 0), low(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    low[f] = std::min({faces[f][0], faces[f][1], faces[f][2]});
    ++start[low[f] + 1];
  }
  for (std::size_t v = 0; v < n; ++v) start[v + 1] += start[v];
  std::vector<std::uint32_t> bucket(nf);
  {
    std::vector<std::uint32_t> next(start.begin(), start.end() - 1);
    for (std::size_t f = 0; f < nf; ++f) bucket[next[low[f]]++] = static_cast<std::uint32_t>(f);
  }
  low.clear();
  low.shrink_to_fit();
  // keep[f]: the face f merges into (itself when it is the first copy).
  std::vector<std::uint32_t> keep(nf);
  std::vector<FaceKey> keys;
  for (std::size_t v = 0; v < n; ++v) {
    keys.clear();
    for (std::uint32_t i = start[v]; i < start[v + 1]; ++i) {
      std::uint32_t v0 = 0;
      keys.push_back(keyOf(faces[bucket[i]], lengths.lengths[bucket[i]], v0));
    }
    for (std::uint32_t i = start[v]; i < start[v + 1]; ++i) {
      const std::uint32_t f = bucket[i];
      keep[f] = f;
      for (std::uint32_t j = start[v]; j < i; ++j) {
        if (keys[j - start[v]] == keys[i - start[v]]) {
          keep[f] = keep[bucket[j]];
          break;
        }
      }
    }
  }
  // The divergence a face adds is linear in its area for a given gradient
  // (areaWeightedDirection), and congruent copies see the same gradient:
  // one copy with the summed area adds what all did.
  std::size_t out = 0;
  std::vector<std::uint32_t> slot(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    if (keep[f] == f) {
      slot[f] = static_cast<std::uint32_t>(out);
      faces[out] = faces[f];
      frames[out] = frames[f];
      ++out;
    } else {
      frames[slot[keep[f]]].area += frames[f].area;
    }
  }
  faces.resize(out);
  frames.erase(frames.begin() + static_cast<std::ptrdiff_t>(out), frames.end());
  faces.shrink_to_fit();
  frames.shrink_to_fit();
  return nf - out;
}

}  // namespace heatgeo::core::heat
