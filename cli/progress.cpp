#include "progress.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace heatgeo::cli {

namespace {
// Work shorter than this draws nothing; then the line is redrawn every kRedraw.
constexpr auto kProgressDelay = std::chrono::seconds(1);
constexpr auto kRedraw = std::chrono::milliseconds(100);
}  // namespace

ProgressLine::ProgressLine(bool enabled)
    : enabled_(enabled), start_(std::chrono::steady_clock::now()) {
  if (enabled_) drawer_ = std::thread([this] { loop(); });
}

ProgressLine::~ProgressLine() {
  if (!enabled_) return;
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  drawer_.join();
  if (drawn_ > 0) {
    std::fprintf(stderr, "\r%*s\r", static_cast<int>(drawn_), "");
    std::fflush(stderr);
  }
}

bool ProgressLine::stderrIsTerminal() {
  return ::isatty(STDERR_FILENO) == 1;
}

void ProgressLine::set(const std::string& phase, double fraction) {
  if (!enabled_) return;
  std::lock_guard lock(mutex_);
  phase_ = phase;
  fraction_ = fraction;
}

core::PrepareProgress ProgressLine::prepareCallback() {
  if (!enabled_) return {};
  return [this](core::PreparePhase phase, double fraction) {
    set(core::preparePhaseName(phase), fraction);
  };
}

void ProgressLine::loop() {
  std::unique_lock lock(mutex_);
  if (wake_.wait_until(lock, start_ + kProgressDelay, [&] { return stop_; })) return;
  while (true) {
    drawLocked();
    if (wake_.wait_for(lock, kRedraw, [&] { return stop_; })) return;
  }
}

void ProgressLine::drawLocked() {
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  char line[160];
  int n = 0;
  if (fraction_ >= 0) {
    n = std::snprintf(line, sizeof line, "heatgeo: %s %3.0f%% %.1f s", phase_.c_str(),
                      100 * fraction_, seconds);
  } else {
    n = std::snprintf(line, sizeof line, "heatgeo: %s %.1f s", phase_.c_str(), seconds);
  }
  if (n < 0) return;
  const auto len = static_cast<std::size_t>(std::min<int>(n, sizeof line - 1));
  // Pads over a longer previous line.
  const int pad = drawn_ > len ? static_cast<int>(drawn_ - len) : 0;
  std::fprintf(stderr, "\r%s%*s", line, pad, "");
  std::fflush(stderr);
  drawn_ = std::max(drawn_, len);
}

}  // namespace heatgeo::cli
