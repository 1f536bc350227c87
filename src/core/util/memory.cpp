#include "core/util/memory.h"

#include <cstdlib>  // defines __GLIBC__ on glibc systems

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace sl {

bool keepFreedImageMemory() {
#if defined(__GLIBC__)
    // 32 MB is glibc's upper limit for the mmap threshold on 64-bit systems.
    const bool a = mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024) == 1;
    const bool b = mallopt(M_TRIM_THRESHOLD, 512 * 1024 * 1024) == 1;
    return a && b;
#else
    return false;
#endif
}

}  // namespace sl
