#include "core/Memory.hpp"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace rangenav {

void reuseLargeAllocations(std::size_t mmap_threshold_bytes) {
#if defined(__GLIBC__)
  // Fixed thresholds also switch off glibc's dynamic adjustment, which only grows the mmap
  // threshold after a freed chunk and so misses the first images of every size.
  mallopt(M_MMAP_THRESHOLD, static_cast<int>(mmap_threshold_bytes));
  mallopt(M_TRIM_THRESHOLD, static_cast<int>(4 * mmap_threshold_bytes));
#else
  (void)mmap_threshold_bytes;
#endif
}

}  // namespace rangenav
