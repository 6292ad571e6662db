#include "toolframe/core/allocator.h"

#include <cstdlib>  // defines __GLIBC__ (via <features.h>) on glibc; without a libc header
                    // first, the test below was always false and this function did nothing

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
