// Process-wide allocator settings for streaming image pipelines.
#pragma once

namespace sl {

// Every decoded sequence allocates tens of MB of maps and clouds and frees the previous ones.
// By default glibc hands blocks of this size straight back to the kernel (mmap threshold,
// heap trimming) and the next sequence faults them in again, page by page — on a virtual
// machine that costs more than decoding a whole sequence. This keeps freed blocks up to 32 MB
// inside the process for reuse (at most a few hundred MB stay reserved). Call once at start-up
// of a program that scans continuously (the app, the CLI, the benchmarks); a no-op where the
// C library has no such settings. Returns whether the settings were applied.
bool keepFreedImageMemory();

}  // namespace sl
