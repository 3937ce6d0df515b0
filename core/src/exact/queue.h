// The window queue of one exact query: a radix heap (Ahuja, Mehlhorn,
// Orlin & Tarjan, "Faster Algorithms for the Shortest Path Problem", JACM
// 1990) over the bits of the keys. A nonnegative double's bits order as its
// value does, and the keys taken out never decrease (a window's children and
// the vertices it reaches are no nearer than it), so an entry waits in the
// bucket of the highest bit where its key differs from the base (a key no
// larger than any waiting) and moves only to lower buckets: a push is an
// append, against a binary heap's log n moves.
//
// The least keys wait apart, sorted (`near_`): a bucket of a few entries is
// sorted there whole when its turn comes, rather than spread over the
// buckets below again and again, one bit at a time. The windows pushed
// meanwhile are mostly children of the one just taken, so they go in near
// the least end.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "tuning.h"

namespace heatgeo::core::exact {

struct Entry {
  std::uint64_t bits;  // the key's bits, never below the base
  std::uint32_t slot;
};

class Queue {
 public:
  bool empty() const { return size_ == 0; }
  std::size_t size() const { return size_; }
  std::size_t capacity() const {
    std::size_t n = near_.capacity();
    for (const auto& b : bucket_) n += b.capacity();
    return n;
  }

  // A key below the base (by round-off only) waits as if equal to it: it is
  // still taken before every larger key, as a heap takes it.
  void push(double key, std::uint32_t slot) {
    const std::uint64_t bits = key > 0 ? std::max(std::bit_cast<std::uint64_t>(key), base_) : base_;
    ++size_;
    if (bits <= (near_.empty() ? base_ : near_.front().bits)) {
      insertNear(Entry{bits, slot});
      return;
    }
    const int b = index(bits);
    bucket_[b].push_back(Entry{bits, slot});
    full_ |= std::uint64_t{1} << b;
  }

  // Removes an entry of least key and returns its slot; not empty.
  std::uint32_t pop() {
    if (near_.empty()) refill();
    const std::uint32_t slot = near_.back().slot;
    near_.pop_back();
    --size_;
    return slot;
  }

  // The slot pop() returns next, or nullptr when that needs a refill.
  const std::uint32_t* peek() const { return near_.empty() ? nullptr : &near_.back().slot; }

 private:
  // One more than the highest bit where bits and the base differ (bits is
  // above the base): 1 to 63, as no key has the sign bit.
  int index(std::uint64_t bits) const { return 64 - std::countl_zero(bits ^ base_); }

  // Into near_, kept in decreasing order (the least at the back); among
  // equal keys the newest is taken first.
  void insertNear(Entry e) {
    near_.push_back(e);
    std::size_t i = near_.size() - 1;
    for (; i > 0 && near_[i - 1].bits < e.bits; --i) near_[i] = near_[i - 1];
    near_[i] = e;
  }

  // near_ is empty: takes the lowest nonempty bucket, whose least key
  // becomes the base. A small bucket is sorted into near_; a larger one is
  // spread over the buckets below, the entries equal to the base into near_.
  void refill() {
    const int b = std::countr_zero(full_);
    full_ &= full_ - 1;
    std::vector<Entry>& from = bucket_[b];
    std::uint64_t least = from.front().bits;
    for (const Entry& e : from) least = std::min(least, e.bits);
    base_ = least;
    if (from.size() <= tuning::kExactQueueSort) {
      near_.assign(from.begin(), from.end());
      std::sort(near_.begin(), near_.end(),
                [](const Entry& x, const Entry& y) { return x.bits > y.bits; });
    } else {
      std::uint64_t filled = 0;
      for (const Entry& e : from) {
        if (e.bits == least) {
          near_.push_back(e);
          continue;
        }
        const int to = index(e.bits);
        bucket_[to].push_back(e);
        filled |= std::uint64_t{1} << to;
      }
      full_ |= filled;
    }
    from.clear();
  }

  // Every entry in near_ is at most every entry in the buckets, and at
  // least the base; bucket b (1 to 63) holds the entries whose highest bit
  // differing from the base is bit b - 1.
  std::vector<Entry> near_;
  std::array<std::vector<Entry>, 64> bucket_;
  std::uint64_t full_ = 0;  // bit b set: bucket b is not empty
  std::uint64_t base_ = 0;
  std::size_t size_ = 0;
};

}  // namespace heatgeo::core::exact
