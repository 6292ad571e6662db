// The batch tools' allocator policy: keep freed memory in the process instead of returning it to
// the operating system, so that the same-sized image buffers of the next frame reuse pages that
// are already mapped. With glibc's defaults every frame's large buffers were fresh mmap / trimmed
// pages, and the page faults cost more than the work (motion-tip: 61 ms per frame instead of 20 on
// a virtual machine with expensive faults; docs/motion-tip.md). Called by the toolframe binary's
// main and by the benchmarks that measure it; a library never changes it on its own.
#pragma once

namespace toolframe {

// glibc: allocations up to 32 MiB (its maximum) from the heap (not mmap), the heap trimmed only
// beyond 512 MiB free at its top. Elsewhere: nothing.
void KeepFreedMemory();

}  // namespace toolframe
