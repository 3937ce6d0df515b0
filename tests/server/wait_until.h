// Waiting for another thread or process to reach a state: the condition is
// polled every millisecond up to a deadline, never assumed after a fixed
// sleep. The caller says what it waited for when the deadline passes.
#pragma once

#include <chrono>
#include <thread>

namespace heatgeo::test {

// True as soon as cond() holds; false if `timeout` passes first.
template <class Cond>
bool waitUntil(const Cond& cond, std::chrono::milliseconds timeout = std::chrono::seconds(30)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!cond()) {
    if (std::chrono::steady_clock::now() >= deadline) return cond();
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

}  // namespace heatgeo::test
