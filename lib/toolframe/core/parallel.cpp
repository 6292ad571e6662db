#include "toolframe/core/parallel.h"

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

namespace toolframe {

void ParallelFor(std::size_t n, int threads, const std::function<void(std::size_t)>& fn) {
  int k =
      threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  k = static_cast<int>(
      std::min<std::size_t>(static_cast<std::size_t>(k), std::max<std::size_t>(1, n)));
  if (k <= 1) {
    for (std::size_t i = 0; i < n; ++i) fn(i);
    return;
  }
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t i = next++; i < n; i = next++) fn(i);
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(k));
  for (int t = 0; t < k; ++t) pool.emplace_back(work);
  for (std::thread& t : pool) t.join();
}

}  // namespace toolframe
