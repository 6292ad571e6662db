#include "toolframe/core/progress.h"

#include <unistd.h>

#include <cmath>

namespace toolframe {

Progress::Progress(std::string label, std::size_t total, std::FILE* stream, bool enabled)
    : label_(std::move(label)),
      total_(total),
      stream_(stream),
      active_(enabled && stream != nullptr && ::isatty(::fileno(stream)) != 0),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

Progress::~Progress() { Finish(); }

void Progress::Advance(std::size_t steps) {
  const std::size_t done = done_.fetch_add(steps) + steps;
  if (!active_ || done >= total_) return;  // the final state is drawn once, by Finish()
  const auto now = std::chrono::steady_clock::now();
  std::lock_guard<std::mutex> lock(mutex_);
  if (now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  Draw(done, false);
}

void Progress::Finish() {
  if (!active_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  Draw(done_.load(), true);
}

void Progress::Draw(std::size_t done, bool final) {
  constexpr int kWidth = 30;
  const double fraction =
      total_ == 0 ? 1.0 : static_cast<double>(done) / static_cast<double>(total_);
  const int filled = static_cast<int>(std::lround(fraction * kWidth));
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::string bar(static_cast<std::size_t>(filled > kWidth ? kWidth : filled), '#');
  bar.resize(kWidth, '.');
  std::fprintf(stream_, "\r%s [%s] %zu/%zu %.1fs%s", label_.c_str(), bar.c_str(), done, total_,
               elapsed_s, final ? "\n" : "");
  std::fflush(stream_);
}

}  // namespace toolframe
