// Process-wide heap policy for processes that run many solves (the worker, the CLI's --local path,
// the benchmarks).
#pragma once

#include <cstddef>

namespace servotune {

// Keeps freed heap memory in the process for reuse instead of handing it back to the OS after each
// solve. A CCP or a bisection makes hundreds of conic solves whose workspaces are the same size
// every time; with glibc's defaults the large vectors of each solve are fresh mappings whose pages
// fault in and are zeroed again, about half the CPU time of a 2-variable 3000-cone solve. Blocks
// up to 32 MB (glibc's limit for the mmap threshold) then come from the heap, and up to
// `max_retained_bytes` of free memory stays mapped. Call once, early in main(). No-op off glibc.
void RetainFreedMemory(std::size_t max_retained_bytes = std::size_t{1} << 30);

}  // namespace servotune
