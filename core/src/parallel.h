// Fork-join helpers for the core's own parallel loops. The caller decides
// how many threads a call may use (PrepareOptions::threads,
// QueryOptions::threads); nothing here keeps a pool or changes
// process-wide state. The calling thread always takes part 0.
#pragma once

#include <cstddef>
#include <exception>
#include <thread>
#include <utility>
#include <vector>

namespace heatgeo::core::detail {

// A thread budget of 0 means "the hardware's": every core this process sees.
inline unsigned resolveThreads(unsigned threads) {
  if (threads != 0) return threads;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : hw;
}

// Runs part(p, parts) for p in [0, parts), part 0 on the calling thread and
// each other part on a thread of its own, and waits for all of them. The
// first exception thrown by any part is rethrown after every part finished.
template <class Part>
void runParts(std::size_t parts, const Part& part) {
  if (parts <= 1) {
    part(std::size_t{0}, std::size_t{1});
    return;
  }
  std::vector<std::exception_ptr> failures(parts);
  std::vector<std::thread> others;
  others.reserve(parts - 1);
  for (std::size_t p = 1; p < parts; ++p) {
    others.emplace_back([&, p] {
      try {
        part(p, parts);
      } catch (...) {
        failures[p] = std::current_exception();
      }
    });
  }
  try {
    part(std::size_t{0}, parts);
  } catch (...) {
    failures[0] = std::current_exception();
  }
  for (std::thread& t : others) t.join();
  for (const std::exception_ptr& f : failures) {
    if (f) std::rethrow_exception(f);
  }
}

// Part `part` of `parts` of [0, count), in contiguous, nearly equal ranges.
template <class Index>
std::pair<Index, Index> partOf(Index count, std::size_t part, std::size_t parts) {
  const Index step = count / static_cast<Index>(parts);
  return {step * static_cast<Index>(part),
          part + 1 == parts ? count : step * static_cast<Index>(part + 1)};
}

}  // namespace heatgeo::core::detail
