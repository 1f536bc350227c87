// Run-time choice between AVX-512, AVX2 + FMA and baseline x86-64 builds of one kernel.
//
// The library is compiled for baseline x86-64 (no -march: Eigen types cross into Debian's PCL,
// whose alignment must match), so hot loops would only see SSE2. A kernel is therefore written
// once as an always-inline body and instantiated three times by SL_SIMD_DISPATCH: inside a
// target("avx512...") wrapper that prefers 512-bit vectors, inside a target("avx2,fma")
// wrapper (both with floating-point contraction on), and as a plain function. The public
// symbol calls the widest one that the CPU supports and that simd::maxLevel() allows (tests
// and benchmarks lower it to compare the builds; the environment variable SLSTUDIO_SIMD =
// baseline | avx2 | avx512 sets it at start-up). On other compilers or architectures the body
// is simply called.
//
//   SL_SIMD_INLINE void scaleBody(const float* x, float k, int n, float* y) { ... }
//   SL_SIMD_DISPATCH(void, scale, (const float* x, float k, int n, float* y), (x, k, n, y))
//
// Only the body and what it inlines get the wider instruction sets; functions it calls out of
// line are baseline code, so keep helpers inline.
#pragma once

#define SL_SIMD_INLINE inline __attribute__((always_inline))

#include <atomic>

namespace sl::simd {

enum class Level { Baseline = 0, Avx2 = 1, Avx512 = 2 };

// The widest level this CPU runs.
Level cpuLevel();
// The widest level kernels may use (at most cpuLevel()); thread-safe, cheap to read.
Level maxLevel();
void setMaxLevel(Level level);  // clamped to cpuLevel()
const char* levelName(Level level);

namespace detail {
extern std::atomic<int> gLevel;
}
inline int activeLevel() { return detail::gLevel.load(std::memory_order_relaxed); }

}  // namespace sl::simd

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)

// The instruction sets of the AVX-512 level (the dispatcher's builds and the hand-written
// kernels of codec/avx512_math.h alike).
#define SL_AVX512_TARGET "avx512f,avx512bw,avx512vl,avx512dq,avx2,fma,prefer-vector-width=512"

#define SL_SIMD_DISPATCH(ret, name, params, args)                                              \
    _Pragma("GCC push_options") _Pragma("GCC optimize(\"fp-contract=fast\")")                \
        __attribute__((target("avx2,fma"))) static ret name##_avx2 params {                 \
        return name##Body args;                                                               \
    }                                                                                        \
    __attribute__((target(SL_AVX512_TARGET)))                                                 \
        static ret name##_avx512 params { return name##Body args; }                          \
    _Pragma("GCC pop_options") static ret name##_base params { return name##Body args; }     \
    ret name params {                                                                        \
        const int level = ::sl::simd::activeLevel();                                         \
        return level >= 2 ? name##_avx512 args : level == 1 ? name##_avx2 args : name##_base args; \
    }

// The same, except that the AVX2 level calls a hand-written `name##Avx2` (a target("avx2,fma")
// function with the same parameters, defined before the macro; see codec/avx2_math.h).
#define SL_SIMD_DISPATCH_HAND_AVX2(ret, name, params, args)                                    \
    _Pragma("GCC push_options") _Pragma("GCC optimize(\"fp-contract=fast\")")                \
    __attribute__((target(SL_AVX512_TARGET)))                                                 \
        static ret name##_avx512 params { return name##Body args; }                          \
    _Pragma("GCC pop_options") static ret name##_base params { return name##Body args; }     \
    ret name params {                                                                        \
        const int level = ::sl::simd::activeLevel();                                         \
        return level >= 2 ? name##_avx512 args : level == 1 ? name##Avx2 args : name##_base args; \
    }

// The same with hand-written kernels at both vector levels: `name##Avx512` (a
// target("avx512f,...") function) and `name##Avx2`.
#define SL_SIMD_DISPATCH_HAND(ret, name, params, args)                                         \
    static ret name##_base params { return name##Body args; }                                \
    ret name params {                                                                        \
        const int level = ::sl::simd::activeLevel();                                         \
        return level >= 2 ? name##Avx512 args : level == 1 ? name##Avx2 args : name##_base args; \
    }

#else

#define SL_SIMD_DISPATCH(ret, name, params, args) \
    ret name params { return name##Body args; }
#define SL_SIMD_DISPATCH_HAND_AVX2(ret, name, params, args) \
    ret name params { return name##Body args; }
#define SL_SIMD_DISPATCH_HAND(ret, name, params, args) \
    ret name params { return name##Body args; }

#endif
