#include "toolframe/core/allocator.h"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace toolframe {

void KeepFreedMemory() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // glibc's maximum on 64-bit systems
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
#endif
}

}  // namespace toolframe
