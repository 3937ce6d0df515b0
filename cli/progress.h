// One updating line on stderr while long work runs ("heatgeo: factorization
// 62% 3.1 s"): only when stderr is a terminal, and only once the work has
// taken kProgressDelay, so quick commands and piped or logged output never
// see it. Cleared when done.
#pragma once

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

#include "heatgeo/heat_solver.h"

namespace heatgeo::cli {

class ProgressLine {
 public:
  // Draws on stderr when `enabled` (ProgressLine::stderrIsTerminal()).
  explicit ProgressLine(bool enabled);
  ~ProgressLine();  // clears the line
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  static bool stderrIsTerminal();

  // The work now in `phase`; `fraction` in [0, 1], or negative when unknown.
  // Safe from any thread.
  void set(const std::string& phase, double fraction = -1);
  // A callback for PrepareOptions::progress that reports here.
  core::PrepareProgress prepareCallback();

 private:
  void loop();
  void drawLocked();

  const bool enabled_;
  const std::chrono::steady_clock::time_point start_;
  const std::chrono::steady_clock::duration delay_;  // nothing is drawn before it
  std::mutex mutex_;
  std::condition_variable wake_;
  std::string phase_;
  double fraction_ = -1;
  bool stop_ = false;
  std::size_t drawn_ = 0;  // characters on the line now
  std::thread drawer_;
};

}  // namespace heatgeo::cli
