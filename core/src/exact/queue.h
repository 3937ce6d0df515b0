// The window queue of one exact query: a radix heap (Ahuja, Mehlhorn,
// Orlin & Tarjan, "Faster Algorithms for the Shortest Path Problem", JACM
// 1990) over the bits of the keys. A nonnegative double's bits order as its
// value does, and the keys taken out never decrease (a window's children and
// the vertices it reaches are no nearer than it), so an entry waits in the
// bucket of the highest bit where its key differs from the last key taken
// and moves only to lower buckets: a push is an append, a pop scans one
// bucket now and then, against a binary heap's log n moves a pop.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace heatgeo::core::exact {

struct Entry {
  std::uint64_t bits;  // the key's bits, never below the last key taken
  std::uint32_t slot;
};

class Queue {
 public:
  bool empty() const { return size_ == 0; }
  std::size_t size() const { return size_; }
  std::size_t capacity() const {
    std::size_t n = 0;
    for (const auto& b : bucket_) n += b.capacity();
    return n;
  }

  // A key below the last one taken (by round-off only) waits as if equal
  // to it: it is still taken before every larger key, as a heap takes it.
  void push(double key, std::uint32_t slot) {
    const std::uint64_t bits = key > 0 ? std::max(std::bit_cast<std::uint64_t>(key), last_) : last_;
    const int b = index(bits);
    bucket_[b].push_back(Entry{bits, slot});
    full_ |= std::uint64_t{1} << b;
    ++size_;
  }

  // Removes an entry of least key and returns its slot; not empty.
  std::uint32_t pop() {
    if (bucket_[0].empty()) refill();
    const std::uint32_t slot = bucket_[0].back().slot;
    bucket_[0].pop_back();
    --size_;
    return slot;
  }

  // The slot pop() returns next, or nullptr when that needs a refill.
  const std::uint32_t* peek() const {
    return bucket_[0].empty() ? nullptr : &bucket_[0].back().slot;
  }

 private:
  // 0 for the last key taken, else one more than the highest bit where
  // the two differ: at most 63, as no key has the sign bit. The argument of
  // countl_zero is never zero, so it needs no test for zero.
  int index(std::uint64_t bits) const { return 63 - std::countl_zero(((bits ^ last_) << 1) | 1); }

  // Takes the lowest nonempty bucket above 0, makes its least key the last
  // taken and spreads its entries over the buckets below.
  void refill() {
    const int b = std::countr_zero(full_ & ~std::uint64_t{1});
    std::vector<Entry>& from = bucket_[b];
    std::uint64_t least = from.front().bits;
    for (const Entry& e : from) least = std::min(least, e.bits);
    last_ = least;
    std::uint64_t filled = 0;
    for (const Entry& e : from) {
      const int to = index(e.bits);
      bucket_[to].push_back(e);
      filled |= std::uint64_t{1} << to;
    }
    from.clear();
    full_ = (full_ & ~(std::uint64_t{1} << b)) | filled;
  }

  std::array<std::vector<Entry>, 64> bucket_;
  // Bit b > 0 set: bucket b is not empty. Bit 0 means nothing (bucket 0 is
  // tested by emptiness).
  std::uint64_t full_ = 0;
  std::uint64_t last_ = 0;
  std::size_t size_ = 0;
};

}  // namespace heatgeo::core::exact
