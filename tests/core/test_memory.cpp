#include <cstdlib>

#include <gtest/gtest.h>

#include "core/util/memory.h"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace sl {
namespace {

// On glibc the settings must really be applied (a header-order slip once made the function a
// silent no-op): after the call, a 16 MB image buffer comes from the heap, where it is reused
// after free, not from a private mapping that free() returns to the kernel.
TEST(Memory, FreedImageBuffersStayInTheProcess) {
#if defined(__SANITIZE_ADDRESS__)
    GTEST_SKIP() << "the address sanitizer replaces the allocator";
#elif defined(__GLIBC__)
    ASSERT_TRUE(keepFreedImageMemory());
    const size_t size = 16u << 20;
    const size_t mappedBefore = mallinfo2().hblkhd;
    void* a = std::malloc(size);
    ASSERT_NE(a, nullptr);
    static_cast<volatile char*>(a)[0] = 1;
    EXPECT_LT(mallinfo2().hblkhd, mappedBefore + size) << "the block was mapped separately";
    std::free(a);
#else
    GTEST_SKIP() << "allocator settings exist for glibc only";
#endif
}

}  // namespace
}  // namespace sl
