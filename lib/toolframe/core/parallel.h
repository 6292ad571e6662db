// Work over items on a few threads: each worker takes the next index until none is left.
#pragma once

#include <cstddef>
#include <functional>

namespace toolframe {

// Calls fn(i) for i in [0, n) on min(threads, n) threads (threads <= 0: the hardware's count; 1 or
// n <= 1: on the caller's thread). fn must be safe to call concurrently for different i. An
// exception escaping fn terminates the program: catch inside fn.
void ParallelFor(std::size_t n, int threads, const std::function<void(std::size_t)>& fn);

}  // namespace toolframe
