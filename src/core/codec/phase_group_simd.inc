// Width-generic body of the hand-written phase-group kernel (phase_kernels.cpp), written in GCC
// vector arithmetic on the lane types VF (float) and VI (int32) so that one source serves 8- and
// 16-lane builds. Included inside a namespace and a `#pragma GCC target` region, after the
// including file has defined, for that region's instruction set:
//   kW                      lanes per vector
//   VF, VI                  the float and int32 vector types of kW lanes
//   VI loadU8(const uchar*) kW bytes widened to int32
//   VF vsqrt(VF)            lane-wise square root
// No includes here: this file is spliced into an enclosing namespace.

#include "core/codec/simd_vec_math.inc"

// U vectors of pixels from pixel i of an N-step group, statements interleaved: the sums S, C
// (and the mean), the phase, and the amplitude ampScale·hypot(S, C).
// kPairs: the weights of frames k and k + N/2 are opposite for S and C and equal for the mean
// (any even group shifted evenly over 2π), so each pair enters as one integer difference (and
// sum): half the conversions and multiply-adds.
// kCoarse: the coarse atan2 (error < 5e-3 rad) for cue groups.
// kQuad: a 4-step group in quadrature (shifts 0, π/2, π, 3π/2 from 0): the pair (0, 2) has no
// sin weight and the pair (1, 3) no cos weight, so S and C are one product each.
// kAmpSq: amp gets ampScale·(S² + C²) (the caller passes the squared scale) instead of
// ampScale·hypot(S, C).
template <int N, bool kAmp, bool kMean, bool kPairs, bool kCoarse, int U, bool kQuad, bool kAmpSq>
SL_VINLINE void phaseGroupBlocks(const uchar* const* r, const VF* cw, const VF* sw, const VF* aw, VF ampScale,
                                 int i, float* __restrict phase, float* __restrict amp,
                                 float* __restrict mean) {
    VF S[U], C[U], A[U], ph[U];
    constexpr int K = kPairs ? N / 2 : N;
    static_assert(!kQuad || (N == 4 && kPairs), "quadrature: 4-step pairs");
#pragma GCC unroll 16
    for (int k = 0; k < K; ++k) {
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) {
            VF v, m;
            if (kPairs) {
                const VI a = loadU8(r[k] + i + kW * j), b = loadU8(r[k + K] + i + kW * j);
                v = toF(a - b);
                m = kMean ? toF(a + b) : v;
            } else {
                v = m = toF(loadU8(r[k] + i + kW * j));
            }
            if (kQuad) {
                if (k == 0) {
                    C[j] = cw[0] * v;
                    if (kMean) A[j] = aw[0] * m;
                } else {
                    S[j] = sw[1] * v;
                    if (kMean) A[j] = aw[1] * m + A[j];
                }
            } else if (k == 0) {
                S[j] = sw[k] * v;
                C[j] = cw[k] * v;
                if (kMean) A[j] = aw[k] * m;
            } else {
                S[j] = sw[k] * v + S[j];
                C[j] = cw[k] * v + C[j];
                if (kMean) A[j] = aw[k] * m + A[j];
            }
        }
    }
    atan2pn<U, kCoarse>(S, C, ph);
#pragma GCC unroll 4
    for (int j = 0; j < U; ++j) {
        storeF(phase + i + kW * j, ph[j]);
        if (kAmp) {
            const VF s2 = S[j] * S[j] + C[j] * C[j];
            storeF(amp + i + kW * j, ampScale * (kAmpSq ? s2 : vsqrt(s2)));
        }
        if (kMean) storeF(mean + i + kW * j, A[j]);
    }
}

// A whole row: four vectors per step, then single vectors, then the scalar kernel.
template <int N, bool kAmp, bool kMean, bool kPairs, bool kCoarse = false, bool kQuad = false, bool kAmpSq = false>
__attribute__((noinline)) void phaseGroupFixedV(const uchar* const* rowsIn, const StepWeights& w, int n,
                                                float* __restrict phase, float* __restrict amp,
                                                float* __restrict mean) {
    const uchar* r[N];
    VF cw[N], sw[N], aw[N];
    for (int k = 0; k < N; ++k) {
        r[k] = rowsIn[k];
        cw[k] = splat(w.c[k]);
        sw[k] = splat(w.s[k]);
        aw[k] = splat(w.a[k]);
    }
    const VF ampScale = splat(kAmpSq ? w.ampScale * w.ampScale : w.ampScale);
    int i = 0;
    for (; i + 4 * kW <= n; i += 4 * kW) {
        // Software prefetch two rows ahead (see avx2::prefetchAhead), once per 64 pixels: every
        // step of 16 lanes, every other step of 8.
        if ((i & 63) == 0)
            for (int k = 0; k < N; ++k) __builtin_prefetch(r[k] + i + avx2::kPrefetchAhead);
        phaseGroupBlocks<N, kAmp, kMean, kPairs, kCoarse, 4, kQuad, kAmpSq>(r, cw, sw, aw, ampScale, i, phase, amp,
                                                                            mean);
    }
    for (; i + kW <= n; i += kW)
        phaseGroupBlocks<N, kAmp, kMean, kPairs, kCoarse, 1, kQuad, kAmpSq>(r, cw, sw, aw, ampScale, i, phase, amp,
                                                                            mean);
    if (i < n) {
        const uchar* tail[N];
        for (int k = 0; k < N; ++k) tail[k] = r[k] + i;
        phaseGroupFixed<N, kAmp, kMean, false>(tail, w, n - i, phase + i, kAmp ? amp + i : nullptr,
                                               kMean ? mean + i : nullptr, nullptr);
        if (kAmpSq)
            for (int k = i; k < n; ++k) amp[k] *= amp[k];
    }
}

// The variant for this group: pairs when frames k and k + N/2 are opposed, the quadrature form
// of a 4-step group, the coarse atan2 and squared amplitude for a cue (`coarse`).
template <int N>
void phaseGroupN(const uchar* const* rows, const StepWeights& w, int n, float* phase, float* amp, float* mean,
                 uchar* maxIO, bool coarse) {
    const bool pairs = N % 2 == 0 && opposedPairs(w);
    const int sel = (amp ? 1 : 0) | (mean ? 2 : 0) | (pairs ? 4 : 0);
    constexpr bool kEven = N % 2 == 0;
    if constexpr (N == 4) {
        if (pairs && quadrature(w)) {
            if (coarse && amp)
                phaseGroupFixedV<4, true, false, true, true, true, true>(rows, w, n, phase, amp, mean);
            else if (coarse && !mean)
                phaseGroupFixedV<4, false, false, true, true, true>(rows, w, n, phase, amp, mean);
            else if (amp && mean)
                phaseGroupFixedV<4, true, true, true, false, true>(rows, w, n, phase, amp, mean);
            else if (amp)
                phaseGroupFixedV<4, true, false, true, false, true>(rows, w, n, phase, amp, mean);
            else if (mean)
                phaseGroupFixedV<4, false, true, true, false, true>(rows, w, n, phase, amp, mean);
            else
                phaseGroupFixedV<4, false, false, true, false, true>(rows, w, n, phase, amp, mean);
            if (maxIO) maxRowsFixed<N>(rows, n, maxIO);
            return;
        }
    }
    if (coarse && sel == 0)
        phaseGroupFixedV<N, false, false, false, true>(rows, w, n, phase, amp, mean);
    else if (coarse && sel == 4)
        phaseGroupFixedV<N, false, false, kEven, true>(rows, w, n, phase, amp, mean);
    else if (coarse && sel == 1)
        phaseGroupFixedV<N, true, false, false, true, false, true>(rows, w, n, phase, amp, mean);
    else if (coarse && sel == 5)
        phaseGroupFixedV<N, true, false, kEven, true, false, true>(rows, w, n, phase, amp, mean);
    else switch (sel) {
        case 0: phaseGroupFixedV<N, false, false, false>(rows, w, n, phase, amp, mean); break;
        case 1: phaseGroupFixedV<N, true, false, false>(rows, w, n, phase, amp, mean); break;
        case 2: phaseGroupFixedV<N, false, true, false>(rows, w, n, phase, amp, mean); break;
        case 3: phaseGroupFixedV<N, true, true, false>(rows, w, n, phase, amp, mean); break;
        case 4: phaseGroupFixedV<N, false, false, kEven>(rows, w, n, phase, amp, mean); break;
        case 5: phaseGroupFixedV<N, true, false, kEven>(rows, w, n, phase, amp, mean); break;
        case 6: phaseGroupFixedV<N, false, true, kEven>(rows, w, n, phase, amp, mean); break;
        default: phaseGroupFixedV<N, true, true, kEven>(rows, w, n, phase, amp, mean); break;
    }
    if (maxIO) maxRowsFixed<N>(rows, n, maxIO);
}

// The rows: the unrolled kernel of the group's size, or the body for other sizes.
SL_VINLINE void phaseGroupRowV(const uchar* const* rows, const StepWeights& w, int n, float* phase, float* amp,
                               float* mean, uchar* maxIO) {
    switch (w.size()) {
#define SL_CASE(N) \
    case N: return phaseGroupN<N>(rows, w, n, phase, amp, mean, maxIO, false);
        SL_PHASE_GROUP_SIZES(SL_CASE)
#undef SL_CASE
        default: return phaseGroupRowBody(rows, w, n, phase, amp, mean, maxIO);
    }
}
// The cue variant: the coarse atan2, and B² for the amplitude.
SL_VINLINE void cuePhaseGroupRowV(const uchar* const* rows, const StepWeights& w, int n, float* phase,
                                  uchar* maxIO, float* ampSq) {
    switch (w.size()) {
#define SL_CASE(N) \
    case N: return phaseGroupN<N>(rows, w, n, phase, ampSq, nullptr, maxIO, true);
        SL_PHASE_GROUP_SIZES(SL_CASE)
#undef SL_CASE
        default: return cuePhaseGroupRowBody(rows, w, n, phase, maxIO, ampSq);
    }
}

#undef SL_VINLINE
