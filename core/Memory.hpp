#pragma once
/// \file Memory.hpp
/// Process-wide allocator policy for programs that handle one image after another.
#include <cstddef>

namespace rangenav {

/// Keeps large buffers (range images, clouds, tables, grids: a few MB each) in the heap for the
/// next image instead of returning them to the kernel on free: glibc otherwise serves every
/// allocation above its mmap threshold with fresh pages, and each image then pays for thousands
/// of page faults (16 images through readers.range -> filters.project: 42 572 minor faults and
/// 30-40 ms per stage under load, against 8 199 faults and 0.5-1 ms with this policy).
/// Sets glibc's mmap threshold to `mmap_threshold_bytes` (by default 32 MiB, glibc's upper
/// limit) and its trim threshold to four times that; no effect with other C libraries.
/// Call once, at the start of main().
void reuseLargeAllocations(std::size_t mmap_threshold_bytes = std::size_t{32} << 20);

}  // namespace rangenav
