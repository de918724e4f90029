// Long work shows progress on a terminal and stays quiet when piped or with --json.
#pragma once

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>

namespace identify {

class Progress {
 public:
  /// Enabled only if `enabled` and stderr is a terminal.
  explicit Progress(bool enabled);
  ~Progress();
  /// Starts a stage of `total` steps ("multistart", 64).
  void Start(const std::string& stage, int total);
  /// One more step done (thread safe); redraws at most every 100 ms.
  void Step(int steps = 1);
  /// Ends the current stage and clears the line.
  void Finish();
  bool enabled() const { return enabled_; }

 private:
  void Draw(bool force);
  bool enabled_;
  std::mutex mutex_;
  std::string stage_;
  int total_ = 0;
  std::atomic<int> done_{0};
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace identify
