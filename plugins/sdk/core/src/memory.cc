#include "servotune/sdk/memory.h"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <algorithm>
#include <climits>

namespace servotune {

void RetainFreedMemory(std::size_t max_retained_bytes) {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, static_cast<int>(std::min<std::size_t>(max_retained_bytes, INT_MAX)));
#else
  (void)max_retained_bytes;
#endif
}

}  // namespace servotune
