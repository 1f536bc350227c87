#include "core/util/simd_dispatch.h"

#include <cstdlib>
#include <cstring>

namespace sl::simd {

Level cpuLevel() {
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
    static const Level level = [] {
        __builtin_cpu_init();
        if (!(__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))) return Level::Baseline;
        if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
            __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq"))
            return Level::Avx512;
        return Level::Avx2;
    }();
    return level;
#else
    return Level::Baseline;
#endif
}

namespace {
int initialLevel() {
    int level = static_cast<int>(cpuLevel());
    if (const char* env = std::getenv("SLSTUDIO_SIMD")) {
        if (!std::strcmp(env, "baseline")) level = 0;
        else if (!std::strcmp(env, "avx2")) level = level < 1 ? level : 1;
    }
    return level;
}
}  // namespace

namespace detail {
std::atomic<int> gLevel{initialLevel()};
}

Level maxLevel() { return static_cast<Level>(activeLevel()); }

void setMaxLevel(Level level) {
    const int l = static_cast<int>(level), cpu = static_cast<int>(cpuLevel());
    detail::gLevel.store(l < cpu ? l : cpu, std::memory_order_relaxed);
}

const char* levelName(Level level) {
    switch (level) {
        case Level::Avx512: return "avx512";
        case Level::Avx2: return "avx2+fma";
        default: return "baseline";
    }
}

}  // namespace sl::simd
