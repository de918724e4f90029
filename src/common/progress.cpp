#include "identify/common/progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace identify {

Progress::Progress(bool enabled) : enabled_(enabled && ::isatty(STDERR_FILENO)) {}

Progress::~Progress() {
  if (!stage_.empty()) Finish();
}

void Progress::Start(const std::string& stage, int total) {
  std::lock_guard<std::mutex> lock(mutex_);
  stage_ = stage;
  total_ = total;
  done_ = 0;
  start_ = last_draw_ = std::chrono::steady_clock::now();
  Draw(true);
}

void Progress::Step(int steps) {
  done_ += steps;
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  Draw(false);
}

void Progress::Finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (enabled_) std::fprintf(stderr, "\r\033[K");
  stage_.clear();
}

void Progress::Draw(bool force) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (!force && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  const double seconds = std::chrono::duration<double>(now - start_).count();
  const int done = done_.load();
  const int width = 30;
  const int filled = total_ > 0 ? width * done / total_ : 0;
  std::string bar(static_cast<size_t>(filled), '#');
  bar.resize(width, '.');
  std::fprintf(stderr, "\r\033[K%-22s [%s] %d/%d  %.1f s", stage_.c_str(), bar.c_str(), done, total_, seconds);
  std::fflush(stderr);
}

}  // namespace identify
