#include "progress.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>

namespace heatgeo::cli {

namespace {
// Work shorter than the delay draws nothing; then the line is redrawn every
// kRedraw. HEATGEO_PROGRESS_DELAY (seconds, default 1) sets the delay.
constexpr double kProgressDelaySeconds = 1.0;
constexpr auto kRedraw = std::chrono::milliseconds(100);

std::chrono::steady_clock::duration progressDelay() {
  double seconds = kProgressDelaySeconds;
  if (const char* text = std::getenv("HEATGEO_PROGRESS_DELAY")) {
    char* end = nullptr;
    const double v = std::strtod(text, &end);
    if (end != text && *end == '\0' && v >= 0 && v <= 3600) seconds = v;
  }
  return std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(seconds));
}
}  // namespace

ProgressLine::ProgressLine(bool enabled)
    : enabled_(enabled), start_(std::chrono::steady_clock::now()), delay_(progressDelay()) {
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
  // kDone is no step of its own: the line keeps the last one until the
  // command names its next (solving) or clears the line.
  return [this](core::PreparePhase phase, double fraction) {
    if (phase != core::PreparePhase::kDone) set(core::preparePhaseName(phase), fraction);
  };
}

void ProgressLine::loop() {
  std::unique_lock lock(mutex_);
  if (wake_.wait_until(lock, start_ + delay_, [&] { return stop_; })) return;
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
