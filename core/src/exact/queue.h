// The window queue of one exact query: a bucket queue (Dial, "Algorithm
// 360", CACM 1969) over the keys. The keys taken out never decrease (a
// window's children and the vertices it reaches are no nearer than it), so
// an entry waits unsorted in the bucket of floor(key / width) and is
// ordered only when its bucket's turn comes, by one sort of that bucket: a
// push is an append, a pop takes the last of a sorted vector. With the
// width a fraction of the mean edge length, a bucket holds some tens of
// windows; those pushed into the bucket being taken are mostly children of
// the window just taken, so they go in near its least end.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace heatgeo::core::exact {

struct Entry {
  double key;
  std::uint32_t slot;
};

class Queue {
 public:
  // width > 0: the span of keys a bucket holds.
  explicit Queue(double width) : inv_width_(1 / width) {}

  bool empty() const { return size_ == 0; }
  std::size_t size() const { return size_; }
  std::size_t bytes() const {
    std::size_t n = now_.capacity();
    for (const auto& b : bucket_) n += b.capacity();
    for (const auto& b : spare_) n += b.capacity();
    return n * sizeof(Entry) + (bucket_.capacity() + spare_.capacity()) * sizeof(bucket_[0]);
  }

  // A key below the bucket being taken (by round-off only) joins that
  // bucket: it is still taken in its order among the keys there.
  void push(double key, std::uint32_t slot) {
    ++size_;
    const double at = key * inv_width_;
    if (!(at >= static_cast<double>(current_ + 1))) {
      insertNow(Entry{key, slot});
      return;
    }
    const std::size_t b = static_cast<std::size_t>(at) - offset_;
    if (b >= bucket_.size()) bucket_.resize(b + 1);
    std::vector<Entry>& into = bucket_[b];
    if (into.capacity() == 0 && !spare_.empty()) {
      into.swap(spare_.back());
      spare_.pop_back();
    }
    into.push_back(Entry{key, slot});
  }

  // Removes an entry of least key and returns its slot; not empty.
  std::uint32_t pop() {
    if (now_.empty()) advance();
    const std::uint32_t slot = now_.back().slot;
    now_.pop_back();
    --size_;
    return slot;
  }

  // The slot pop() would return now, or nullptr when that needs a refill.
  const std::uint32_t* peek() const { return now_.empty() ? nullptr : &now_.back().slot; }

 private:
  // Into now_, kept in decreasing order (the least at the back); among
  // equal keys the newest is taken first.
  void insertNow(Entry e) {
    now_.push_back(e);
    std::size_t i = now_.size() - 1;
    for (; i > 0 && now_[i - 1].key < e.key; --i) now_[i] = now_[i - 1];
    now_[i] = e;
  }

  // The current bucket is spent: takes the next nonempty one (there is
  // one, the queue is not empty) and sorts it. The spent one's memory
  // waits for a bucket to come. Once the buckets passed are half the array,
  // they are dropped from its front, so it spans the keys waiting, not all
  // the keys taken.
  void advance() {
    do {
      ++current_;
    } while (bucket_[current_ - offset_].empty());
    if (now_.capacity() > 0) {
      spare_.emplace_back();
      spare_.back().swap(now_);
    }
    now_.swap(bucket_[current_ - offset_]);
    std::sort(now_.begin(), now_.end(),
              [](const Entry& a, const Entry& b) { return a.key > b.key; });
    const std::size_t passed = current_ + 1 - offset_;
    if (passed >= kMinDrop && 2 * passed >= bucket_.size()) {
      bucket_.erase(bucket_.begin(), bucket_.begin() + static_cast<std::ptrdiff_t>(passed));
      offset_ = current_ + 1;
    }
  }

  static constexpr std::size_t kMinDrop = 1024;  // buckets passed before any are dropped

  double inv_width_;
  std::vector<Entry> now_;                 // the current bucket, in decreasing order
  std::vector<std::vector<Entry>> spare_;  // empty buffers of spent buckets
  // bucket_[b - offset_] holds the keys whose key / width is in [b, b + 1),
  // for b > current_ (the bucket in now_).
  std::vector<std::vector<Entry>> bucket_;
  std::size_t offset_ = 0;
  std::size_t current_ = 0;
  std::size_t size_ = 0;
};

}  // namespace heatgeo::core::exact
