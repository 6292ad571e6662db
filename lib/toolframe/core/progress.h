// Progress for long batch work: a one-line bar on a terminal, nothing when output is redirected
// (so logs and tests stay clean). Thread-safe: Advance() may be called from worker threads.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdio>
#include <mutex>
#include <string>

namespace toolframe {

class Progress {
 public:
  // `stream` is written only when it is a terminal and `enabled` is true.
  Progress(std::string label, std::size_t total, std::FILE* stream = stderr, bool enabled = true);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void Advance(std::size_t steps = 1);
  void Finish();
  bool active() const { return active_; }

 private:
  void Draw(std::size_t done, bool final);
  std::string label_;
  std::size_t total_;
  std::FILE* stream_;
  bool active_;
  std::atomic<std::size_t> done_{0};
  std::mutex mutex_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
  bool finished_ = false;
};

}  // namespace toolframe
