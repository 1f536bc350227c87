#include "core/codec/phase_shift_3_unwrap.h"

#include "core/codec/avx2_math.h"
#include "core/codec/avx512_math.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "core/codec/phase_chain.h"
#include "core/codec/phase_ripple.h"
#include "core/error.h"
#include "core/util/simd_dispatch.h"

namespace sl {

cv::Mat PhaseShift3UnwrapEncoder::axisPattern(int k, const CodecAxis& a) const {
    return phaseGroupPattern(k, 3, double(a.length) / kPeriods, a.length);
}

void PhaseShift3UnwrapDecoder::setReference(cv::Point pixel, double coordinate, bool vertical) {
    ref_[vertical ? 1 : 0] = Reference{pixel, coordinate};
}

namespace {
// Phases are handled in cycles (φ/2π) so wrapping is a plain rounding.
// Rounding by the 1.5·2^23 trick (two additions, no conversion, vectorises in every build).
SL_SIMD_INLINE float wrapHalf(float d) {
    const float magic = 12582912.f;
    return d - ((d + magic) - magic);
}

// A mixed pixel on a depth edge sits halfway between the two phases; π/4 per step keeps the
// fill from crossing an edge in two half steps (smooth surfaces change far less per pixel).
constexpr float kMaxStep = 0.125f;  // π/4 in cycles
constexpr int kBlock = 16;          // seed search block (px)
// Fill state per pixel: 0..3 = quality level of a pixel still to unwrap, then the settled
// states below, which all have bit 2 set (scanRow tests eight states at once by it).
constexpr uchar kMasked = 4, kDone = 5, kDeferred = 6;
// The state of a pixel unwrapped in further region i < 16 (see decodeAxis), settled like the
// others (above 3, bit 2 set) and distinct from them.
constexpr uchar regionState(int i) {
    return static_cast<uchar>(0x84 | (i << 3));
}

// Row runs of level-0 pixels with a weighted union-find (buildLevelZeroRuns).
struct RunSet {
    std::vector<int32_t> x0, x1, parent, pot, rowStart;
    // After buildLevelZeroRuns: per run its root and potential relative to it; per root the
    // pixel count, the range of its runs' end values (cycles) and its rows.
    std::vector<int32_t> root, rootPot, yMin, yMax;
    std::vector<int64_t> size;
    std::vector<float> lo, hi;
    int32_t find(int32_t r, int32_t& p) {  // root of r; p = potential of r relative to it
        p = 0;
        int32_t root = r;
        while (parent[root] != root) p += pot[root], root = parent[root];
        int32_t acc = p;  // path compression, keeping each node's potential to the root
        while (parent[r] != root) {
            const int32_t next = parent[r], own = pot[r];
            parent[r] = root, pot[r] = acc;
            acc -= own, r = next;
        }
        return root;
    }
};

// Per-thread work buffers, kept between calls: first-touching tens of MB of fresh memory per
// sequence would cost more than the unwrapping itself.
struct Scratch {
    std::vector<float> qual;
    std::vector<uchar> state;
    std::vector<std::vector<int32_t>> rowSeeds;
    std::vector<int32_t> deferred[4];
    RunSet runs;
    std::vector<int8_t> jump;
};
// Not inlined: inlined, the thread-local address is recomputed (a __tls_get_addr call) inside
// the fill's loops instead of being kept.
__attribute__((noinline)) Scratch& scratch() {
    thread_local Scratch s;
    return s;
}

// Row kernels, built for AVX-512, AVX2 + FMA and baseline x86-64 (util/simd_dispatch.h).
// Quality of one inner row: q = largest wrapped difference to a valid 4-neighbour (0.5 when
// none is valid or the pixel is masked). Branch-free. The differences themselves are not kept:
// the fill recomputes the few it needs from the phases (see wrappedStep), which costs less
// than writing two frame-sized float maps.
SL_SIMD_INLINE void qualityRowBody(const float* __restrict cr, const float* __restrict up,
                                   const float* __restrict dn, const uchar* __restrict v,
                                   const uchar* __restrict vu, const uchar* __restrict vd, int w,
                                   float* __restrict q) {
    // cr, up, dn: the wrapped phase (cycles) of this row and its neighbours.
    for (int x = 1; x < w - 1; ++x) {
        const float p = cr[x];
        const float sl = wrapHalf(p - cr[x - 1]), su = wrapHalf(p - up[x]);
        const float el = std::fabs(sl), er = std::fabs(wrapHalf(p - cr[x + 1]));
        const float eu = std::fabs(su), ed = std::fabs(wrapHalf(p - dn[x]));
        // Validity as floats: float-only selects keep the wide-vector builds vectorised.
        const float fl = v[x - 1], fr = v[x + 1], fu = vu[x], fd = vd[x], fc = v[x];
        const float dl = fl > 0.f ? el : -1.f, dr = fr > 0.f ? er : -1.f;
        const float du = fu > 0.f ? eu : -1.f, dd = fd > 0.f ? ed : -1.f;
        const float m1 = dl > dr ? dl : dr, m2 = du > dd ? du : dd;
        const float worst = m1 > m2 ? m1 : m2;
        const float qq = worst < 0.f ? 0.5f : worst;
        q[x] = fc > 0.f ? qq : 0.5f;
    }
}
// Quality and state of one inner row in one pass: qualityRowBody, then the pixel's quality level
// (q above none, one, two or all three thresholds) or kMasked, and jump[x] = round(u[x] − u[x−1])
// ∈ {−1, 0, 1} for the phase u in cycles: where the wrapped phase restarts.
SL_SIMD_INLINE void qualityLevelRowBody(const float* __restrict cr, const float* __restrict up,
                                        const float* __restrict dn, const uchar* __restrict v,
                                        const uchar* __restrict vu, const uchar* __restrict vd, int w,
                                        float* __restrict q, float t0,
                                        float t1, float t2, uchar* __restrict st, int8_t* __restrict jump) {
    qualityRowBody(cr, up, dn, v, vu, vd, w, q);
    for (int x = 1; x < w - 1; ++x) {
        const float qq = q[x];
        const int l = (qq > t0) + (qq > t1) + (qq > t2);
        st[x] = v[x] ? static_cast<uchar>(l) : kMasked;
        const float d = cr[x] - cr[x - 1];
        jump[x] = static_cast<int8_t>((d > 0.5f ? 1.f : 0.f) - (d < -0.5f ? 1.f : 0.f));
    }
}
#define SL_QROW_ARGS                                                                              \
    const float *__restrict cr, const float *__restrict up, const float *__restrict dn,          \
        const uchar *__restrict v, const uchar *__restrict vu, const uchar *__restrict vd, int w, \
        float *__restrict q
#define SL_QROW_CALL cr, up, dn, v, vu, vd, w, q
// Histogram bin of each pixel in state `label`: floor(U) + 64, clamped to [0, 126]; 127 for the
// others.
SL_SIMD_INLINE void binBody(const float* __restrict U, const uchar* __restrict st, int n, uchar label,
                            uchar* __restrict bin) {
    const float magic = 12582912.f;
    for (int i = 0; i < n; ++i) {
        const float u = U[i], r = (u + magic) - magic;
        float b = (r > u ? r - 1.f : r) + 64.f;
        b = b < 0.f ? 0.f : (b > 126.f ? 126.f : b);
        const float s = st[i];
        bin[i] = static_cast<uchar>(s == float(label) ? b : 127.f);
    }
}
// coordinate = (U + k)·p; the mask keeps only unwrapped pixels.
SL_SIMD_INLINE void finishBody(const float* __restrict U, const uchar* __restrict st, int n, float k, float p,
                               float* __restrict coord, uchar* __restrict mask) {
    for (int i = 0; i < n; ++i) {
        coord[i] = (U[i] + k) * p;
        const float s = st[i], m = mask[i];
        mask[i] = static_cast<uchar>(s == float(kDone) ? m : 0.f);
    }
}
SL_SIMD_DISPATCH(void, bin,
                 (const float* __restrict U, const uchar* __restrict st, int n, uchar label, uchar* __restrict bin),
                 (U, st, n, label, bin))
SL_SIMD_DISPATCH(void, finish,
                 (const float* __restrict U, const uchar* __restrict st, int n, float k, float p,
                  float* __restrict coord, uchar* __restrict mask),
                 (U, st, n, k, p, coord, mask))
#if defined(SL_HAVE_AVX2_KERNELS)
#pragma GCC push_options
#pragma GCC optimize("fp-contract=fast")
namespace {
// 8 validity bytes as float lane masks.
__attribute__((target("avx2,fma"), always_inline)) inline __m256 valid8(const uchar* p) {
    const __m128i b = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p));
    return _mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_cvtepu8_epi32(b), _mm256_setzero_si256()));
}
// wrapHalf, 8 lanes (the same magic-number rounding).
__attribute__((target("avx2,fma"), always_inline)) inline __m256 wrapHalf8(__m256 d) {
    const __m256 magic = _mm256_set1_ps(12582912.f);
    return _mm256_sub_ps(d, _mm256_sub_ps(_mm256_add_ps(d, magic), magic));
}
// 8 int32 lanes in [−128, 127] as bytes.
__attribute__((target("avx2,fma"), always_inline)) inline void storeBytes8(__m256i v, void* out) {
    const __m128i w16 = _mm_packs_epi32(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(out), _mm_packs_epi16(w16, w16));
}
}  // namespace
// qualityLevelRowBody in AVX2, one pass, 8 pixels per step: the validity bytes become lane masks
// once, and state and jump are packed straight to bytes. The same arithmetic as the body.
__attribute__((target("avx2,fma"))) void qualityLevelRowAvx2(SL_QROW_ARGS, float t0, float t1, float t2,
                                                             uchar* __restrict st, int8_t* __restrict jump) {
    const __m256 absMask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
    const __m256 minus1 = _mm256_set1_ps(-1.f), half = _mm256_set1_ps(0.5f), nhalf = _mm256_set1_ps(-0.5f);
    const __m256 T0 = _mm256_set1_ps(t0), T1 = _mm256_set1_ps(t1), T2 = _mm256_set1_ps(t2);
    const __m256i masked = _mm256_set1_epi32(kMasked);
    int x = 1;
    for (; x + 8 <= w - 1; x += 8) {
        const __m256 p = _mm256_loadu_ps(cr + x);
        const __m256 dl0 = _mm256_sub_ps(p, _mm256_loadu_ps(cr + x - 1));
        const __m256 sl = wrapHalf8(dl0);
        const __m256 sr = wrapHalf8(_mm256_sub_ps(p, _mm256_loadu_ps(cr + x + 1)));
        const __m256 su = wrapHalf8(_mm256_sub_ps(p, _mm256_loadu_ps(up + x)));
        const __m256 sd = wrapHalf8(_mm256_sub_ps(p, _mm256_loadu_ps(dn + x)));
        const __m256 dl = _mm256_blendv_ps(minus1, _mm256_and_ps(sl, absMask), valid8(v + x - 1));
        const __m256 dr = _mm256_blendv_ps(minus1, _mm256_and_ps(sr, absMask), valid8(v + x + 1));
        const __m256 du = _mm256_blendv_ps(minus1, _mm256_and_ps(su, absMask), valid8(vu + x));
        const __m256 dd = _mm256_blendv_ps(minus1, _mm256_and_ps(sd, absMask), valid8(vd + x));
        const __m256 worst = _mm256_max_ps(_mm256_max_ps(dl, dr), _mm256_max_ps(du, dd));
        const __m256 qq = _mm256_blendv_ps(worst, half, _mm256_cmp_ps(worst, _mm256_setzero_ps(), _CMP_LT_OQ));
        const __m256 vc = valid8(v + x);
        const __m256 qv = _mm256_blendv_ps(half, qq, vc);
        _mm256_storeu_ps(q + x, qv);
        // Level: q above none, one, two or all three thresholds (each compare is −1).
        const __m256i above = _mm256_add_epi32(
            _mm256_add_epi32(_mm256_castps_si256(_mm256_cmp_ps(qv, T0, _CMP_GT_OQ)),
                             _mm256_castps_si256(_mm256_cmp_ps(qv, T1, _CMP_GT_OQ))),
            _mm256_castps_si256(_mm256_cmp_ps(qv, T2, _CMP_GT_OQ)));
        const __m256i level = _mm256_sub_epi32(_mm256_setzero_si256(), above);
        storeBytes8(_mm256_castps_si256(_mm256_blendv_ps(_mm256_castsi256_ps(masked), _mm256_castsi256_ps(level), vc)),
                st + x);
        // jump = (d > ½) − (d < −½) = [d < −½ mask] − [d > ½ mask]
        storeBytes8(_mm256_sub_epi32(_mm256_castps_si256(_mm256_cmp_ps(dl0, nhalf, _CMP_LT_OQ)),
                                 _mm256_castps_si256(_mm256_cmp_ps(dl0, half, _CMP_GT_OQ))),
                jump + x);
    }
    if (x < w - 1) {
        const int o = x - 1;  // the body covers its pixels 1 .. w' − 2
        qualityLevelRowBody(cr + o, up + o, dn + o, v + o, vu + o, vd + o, w - o, q + o, t0, t1, t2, st + o,
                            jump + o);
    }
}
#pragma GCC pop_options

// The same in AVX-512, 16 pixels per step: validity, thresholds and jumps as mask registers,
// state and jump bytes written by masked byte moves.
SL_AVX512_BEGIN
void qualityLevelRowAvx512(SL_QROW_ARGS, float t0, float t1, float t2, uchar* __restrict st,
                           int8_t* __restrict jump) {
    const __m512 magic = _mm512_set1_ps(12582912.f);
    const auto wrap = [&](__m512 d) { return _mm512_sub_ps(d, _mm512_sub_ps(_mm512_add_ps(d, magic), magic)); };
    const auto valid = [](const uchar* p) {
        const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
        return _mm_test_epi8_mask(b, b);
    };
    const __m512 minus1 = _mm512_set1_ps(-1.f), half = _mm512_set1_ps(0.5f), nhalf = _mm512_set1_ps(-0.5f);
    const __m512 T0 = _mm512_set1_ps(t0), T1 = _mm512_set1_ps(t1), T2 = _mm512_set1_ps(t2);
    const __m128i one = _mm_set1_epi8(1), masked = _mm_set1_epi8(static_cast<char>(kMasked));
    int x = 1;
    for (; x + 16 <= w - 1; x += 16) {
        const __m512 p = _mm512_loadu_ps(cr + x);
        const __m512 dl0 = _mm512_sub_ps(p, _mm512_loadu_ps(cr + x - 1));
        const __m512 el = _mm512_abs_ps(wrap(dl0));
        const __m512 er = _mm512_abs_ps(wrap(_mm512_sub_ps(p, _mm512_loadu_ps(cr + x + 1))));
        const __m512 eu = _mm512_abs_ps(wrap(_mm512_sub_ps(p, _mm512_loadu_ps(up + x))));
        const __m512 ed = _mm512_abs_ps(wrap(_mm512_sub_ps(p, _mm512_loadu_ps(dn + x))));
        const __m512 dl = _mm512_mask_blend_ps(valid(v + x - 1), minus1, el);
        const __m512 dr = _mm512_mask_blend_ps(valid(v + x + 1), minus1, er);
        const __m512 du = _mm512_mask_blend_ps(valid(vu + x), minus1, eu);
        const __m512 dd = _mm512_mask_blend_ps(valid(vd + x), minus1, ed);
        const __m512 worst = _mm512_max_ps(_mm512_max_ps(dl, dr), _mm512_max_ps(du, dd));
        const __m512 qq = _mm512_mask_blend_ps(_mm512_cmp_ps_mask(worst, _mm512_setzero_ps(), _CMP_LT_OQ), worst, half);
        const __mmask16 vc = valid(v + x);
        const __m512 qv = _mm512_mask_blend_ps(vc, half, qq);
        _mm512_storeu_ps(q + x, qv);
        // Level: the number of thresholds q is above; kMasked where the pixel is not valid.
        const __m128i level = _mm_add_epi8(
            _mm_add_epi8(_mm_maskz_mov_epi8(_mm512_cmp_ps_mask(qv, T0, _CMP_GT_OQ), one),
                         _mm_maskz_mov_epi8(_mm512_cmp_ps_mask(qv, T1, _CMP_GT_OQ), one)),
            _mm_maskz_mov_epi8(_mm512_cmp_ps_mask(qv, T2, _CMP_GT_OQ), one));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(st + x), _mm_mask_mov_epi8(masked, vc, level));
        // jump = (d > ½) − (d < −½)
        _mm_storeu_si128(reinterpret_cast<__m128i*>(jump + x),
                         _mm_sub_epi8(_mm_maskz_mov_epi8(_mm512_cmp_ps_mask(dl0, half, _CMP_GT_OQ), one),
                                      _mm_maskz_mov_epi8(_mm512_cmp_ps_mask(dl0, nhalf, _CMP_LT_OQ), one)));
    }
    if (x < w - 1) {
        const int o = x - 1;  // the body covers its pixels 1 .. w' − 2
        qualityLevelRowBody(cr + o, up + o, dn + o, v + o, vu + o, vd + o, w - o, q + o, t0, t1, t2, st + o,
                            jump + o);
    }
}
SL_AVX512_END
#endif
SL_SIMD_DISPATCH_HAND(void, qualityLevelRow,
                           (SL_QROW_ARGS, float t0, float t1, float t2, uchar* __restrict st,
                            int8_t* __restrict jump),
                           (SL_QROW_CALL, t0, t1, t2, st, jump))

// The step from an unwrapped pixel's phase u to a neighbour's phase v (cycles): the wrapped
// difference, in [−½, ½]. Both hold their wrapped phase plus an integer (v is still wrapped or
// was unwrapped before), so no unwrapped value drifts from its wrapped phase by round-off.
inline float wrappedStep(float v, float u) { return wrapHalf(v - u); }

// One level of the fill (pointers by value, so the compiler keeps them in registers). U holds
// the phase in cycles: wrapped where the pixel is still to unwrap, unwrapped where it is done.
struct FillLevel {
    uchar* st;
    float* U;
    int32_t w;
    int level;
    std::vector<int32_t>* deferred;  // [4]
    uchar done;                      // the state of an unwrapped pixel of this region
};

// Scan of the row at offset `off` (±w) next to the span [x0, x1] (pixel indices): a reachable
// pixel of this level is unwrapped from its neighbour in the span and becomes a seed, one per
// run (the rest of the run is reached by that seed's own extension); a reachable worse pixel
// is unwrapped and deferred. Returns the number of new seeds.
long scanRow(const FillLevel& f, int32_t x0, int32_t x1, int32_t off, std::vector<int32_t>& out) {
    uchar* const st = f.st;
    float* const U = f.U;
    const int L = f.level;
    long pushed = 0;
    bool inRun = false;
    for (int32_t i = x0; i <= x1; ++i) {
        const int32_t j = i + off;
        // Eight settled pixels at once (states 4..6 all have bit 2 set, 0..3 none): typically
        // the row the sweep came from.
        if (i + 8 <= x1 + 1) {
            uint64_t word;
            std::memcpy(&word, st + j, 8);
            if ((word & 0x0404040404040404ull) == 0x0404040404040404ull) {
                inRun = false;
                i += 7;
                continue;
            }
        }
        const int c = st[j];
        if (c > 3) {
            inRun = false;
            continue;
        }
        if (c <= L && inRun && std::fabs(wrappedStep(U[j], U[j - 1])) <= kMaxStep) continue;
        const float d = wrappedStep(U[j], U[i]);
        if (std::fabs(d) > kMaxStep) {
            inRun = false;
            continue;
        }
        U[j] = U[i] + d;
        if (c <= L) {
            st[j] = f.done;
            out.push_back(j);
            ++pushed;
            inRun = true;
        } else {
            st[j] = kDeferred;
            f.deferred[c].push_back(j);
            inRun = false;
        }
    }
    return pushed;
}

// All seeds of one row: each is extended left and right along the row as far as the level
// and the step limit allow (a worse pixel met on the way is unwrapped and deferred), then the
// rows above and below the span are scanned. Returns the number of new seeds.
long fillRow(const FillLevel& f, std::vector<int32_t>& seeds, std::vector<int32_t>& above,
             std::vector<int32_t>& below) {
    uchar* const st = f.st;
    float* const U = f.U;
    const int L = f.level;
    long pushed = 0;
    while (!seeds.empty()) {
        const int32_t sd = seeds.back();
        seeds.pop_back();
        int32_t x0 = sd, x1 = sd;
        float u = U[sd];  // the running value stays in a register
        for (;;) {
            const int32_t j = x0 - 1;
            const int c = st[j];
            const float d = wrappedStep(U[j], u);
            if (c > 3 || std::fabs(d) > kMaxStep) break;
            u += d;
            U[j] = u;
            if (c > L) {
                st[j] = kDeferred;
                f.deferred[c].push_back(j);
                break;
            }
            st[j] = f.done;
            x0 = j;
        }
        u = U[sd];
        for (;;) {
            const int32_t j = x1 + 1;
            const int c = st[j];
            const float d = wrappedStep(U[j], u);
            if (c > 3 || std::fabs(d) > kMaxStep) break;
            u += d;
            U[j] = u;
            if (c > L) {
                st[j] = kDeferred;
                f.deferred[c].push_back(j);
                break;
            }
            st[j] = f.done;
            x1 = j;
        }
        pushed += scanRow(f, x0, x1, -f.w, above);
        pushed += scanRow(f, x0, x1, f.w, below);
    }
    return pushed;
}

// Level 0 by row runs. When the first threshold is within the step limit, every difference
// between two 4-neighbours of level 0 is below the limit (a pixel's quality is its largest
// one), so level 0 needs no step tests and its elementary loops carry no residue: the region
// it reaches from the seed is the seed's connected component of level-0 pixels, unwrapped by
// any spanning tree. Runs of level-0 pixels are unwrapped along the row (U = wrapped phase +
// a running integer), then joined to the overlapping runs of the row above by a union-find
// whose weights are the integer offsets between runs. The seed's component is marked done;
// its pixels next to a pixel still to unwrap become the seeds of the usual fill, which then
// defers the worse pixels exactly as the per-pixel fill of level 0 would.

// Builds the level-0 runs of the whole image and their union-find, with the pixel count of each
// component at its root (rs.size). Returns false when there is no level-0 pixel.
bool buildLevelZeroRuns(float* U, const int8_t* jump, const uchar* st, int w, int h, RunSet& rs) {
    rs.x0.clear(), rs.x1.clear(), rs.parent.clear(), rs.pot.clear();
    rs.rowStart.assign(h + 1, 0);
    for (int y = 1; y < h - 1; ++y) {
        rs.rowStart[y] = static_cast<int32_t>(rs.x0.size());
        const long r = static_cast<long>(y) * w;
        const uchar* sr = st + r;
        float* ur = U + r;  // the wrapped phase, unwrapped along each run
        const int8_t* jr = jump + r;
        for (int x = 1; x < w - 1;) {
            uint64_t word;
            if (x + 8 <= w) {  // eight pixels, none of level 0 (no zero byte)
                std::memcpy(&word, sr + x, 8);
                if (((word - 0x0101010101010101ull) & ~word & 0x8080808080808080ull) == 0) {
                    x += 8;
                    continue;
                }
            }
            if (sr[x] != 0) {
                ++x;
                continue;
            }
            // A run starts at x; U = u + n, n = −(jumps since the start). The ring is kMasked,
            // so the run ends inside the row.
            const int32_t x0 = x++;
            float n = 0.f;
            while (sr[x] == 0) {
                if (x + 8 <= w) {  // eight level-0 pixels without a jump
                    uint64_t j8;
                    std::memcpy(&word, sr + x, 8);
                    std::memcpy(&j8, jr + x, 8);
                    if ((word | j8) == 0) {
                        if (n != 0.f)
                            for (int i = 0; i < 8; ++i) ur[x + i] += n;
                        x += 8;
                        continue;
                    }
                }
                n -= static_cast<float>(jr[x]);
                ur[x] += n;
                ++x;
            }
            const int32_t id = static_cast<int32_t>(rs.x0.size());
            rs.x0.push_back(x0), rs.x1.push_back(x - 1), rs.parent.push_back(id), rs.pot.push_back(0);
        }
        rs.rowStart[y + 1] = static_cast<int32_t>(rs.x0.size());
        if (y == 1) continue;
        // Join with the overlapping runs of the row above (two pointers over both sorted lists).
        int32_t a = rs.rowStart[y - 1];
        const int32_t aEnd = rs.rowStart[y];
        for (int32_t b = rs.rowStart[y]; b < rs.rowStart[y + 1]; ++b) {
            while (a < aEnd && rs.x1[a] < rs.x0[b]) ++a;
            for (int32_t c = a; c < aEnd && rs.x0[c] <= rs.x1[b]; ++c) {
                const int32_t x = std::max(rs.x0[b], rs.x0[c]);
                const long i = r + x;
                // potential(b) − potential(c) = k makes U(b) − U(c) the wrapped difference.
                const float du = U[i] - U[i - w];
                const int32_t k = static_cast<int32_t>(kernels::roundNearest(wrappedStep(U[i], U[i - w]) - du));
                int32_t pb, pc;
                const int32_t rb = rs.find(b, pb), rc = rs.find(c, pc);
                if (rb != rc) rs.parent[rb] = rc, rs.pot[rb] = k + pc - pb;
            }
        }
    }
    const int32_t n = static_cast<int32_t>(rs.x0.size());
    rs.rowStart[h] = n;  // rows 0 and h − 1 hold no run; the table stays sorted for runRow
    rs.root.resize(n), rs.rootPot.resize(n);
    rs.size.assign(n, 0);
    rs.lo.assign(n, 1e30f), rs.hi.assign(n, -1e30f);
    rs.yMin.assign(n, h), rs.yMax.assign(n, -1);
    for (int y = 1; y < h - 1; ++y)
        for (int32_t b = rs.rowStart[y]; b < rs.rowStart[y + 1]; ++b) {
            int32_t p;
            const int32_t root = rs.find(b, p);
            rs.root[b] = root, rs.rootPot[b] = p;
            rs.size[root] += rs.x1[b] - rs.x0[b] + 1;
            rs.yMin[root] = std::min(rs.yMin[root], y), rs.yMax[root] = std::max(rs.yMax[root], y);
            const long r = static_cast<long>(y) * w;
            const float u0 = U[r + rs.x0[b]] + p, u1 = U[r + rs.x1[b]] + p;
            rs.lo[root] = std::min(rs.lo[root], std::min(u0, u1));
            rs.hi[root] = std::max(rs.hi[root], std::max(u0, u1));
        }
    return n > 0;
}

// The row of run b.
int runRow(const RunSet& rs, int32_t b) {
    return static_cast<int>(std::upper_bound(rs.rowStart.begin(), rs.rowStart.end(), b) - rs.rowStart.begin()) - 1;
}

// Marks one component of the runs as unwrapped (state `done`): the seed's, or with seed < 0 the
// component rooted at run `root`. Its pixels next to a pixel still to unwrap become the fill's
// seeds; [yLo, yHi] is widened to its rows. Returns false, nothing changed, when the seed is not
// a level-0 pixel.
bool markComponent(float* U, uchar* st, int w, int32_t seed, int32_t root, uchar done, RunSet& rs,
                   std::vector<std::vector<int32_t>>& rows, long& pending, int& yLo, int& yHi) {
    int32_t pSeed = 0;
    if (seed >= 0) {
        if (st[seed] != 0) return false;
        const int sy = seed / w, sx = seed % w;
        int32_t seedRun = -1;
        for (int32_t b = rs.rowStart[sy]; b < rs.rowStart[sy + 1]; ++b)
            if (rs.x0[b] <= sx && sx <= rs.x1[b]) seedRun = b;
        root = rs.root[seedRun], pSeed = rs.rootPot[seedRun];
    }
    for (int y = rs.yMin[root]; y <= rs.yMax[root]; ++y) {
        const long r = static_cast<long>(y) * w;
        for (int32_t b = rs.rowStart[y]; b < rs.rowStart[y + 1]; ++b) {
            if (rs.root[b] != root) continue;
            const int32_t pb = rs.rootPot[b];
            const float off = static_cast<float>(pb - pSeed);
            if (off != 0.f)
                for (int32_t x = rs.x0[b]; x <= rs.x1[b]; ++x) U[r + x] += off;
            std::memset(st + r + rs.x0[b], done, rs.x1[b] - rs.x0[b] + 1);
        }
    }
    yLo = std::min(yLo, rs.yMin[root]), yHi = std::max(yHi, rs.yMax[root]);
    // Seeds of the fill: unwrapped pixels with a 4-neighbour still to unwrap (state 0..3).
    for (int y = rs.yMin[root]; y <= rs.yMax[root]; ++y) {
        const long r = static_cast<long>(y) * w;
        for (int32_t b = rs.rowStart[y]; b < rs.rowStart[y + 1]; ++b) {
            if (rs.root[b] != root) continue;
            for (int32_t x = rs.x0[b]; x <= rs.x1[b]; ++x) {
                const long i = r + x;
                if (x > rs.x0[b] && x + 8 <= rs.x1[b]) {  // x..x+7 inside: left and right are done
                    uint64_t above, below;
                    std::memcpy(&above, st + i - w, 8);
                    std::memcpy(&below, st + i + w, 8);
                    if ((above & below & 0x0404040404040404ull) == 0x0404040404040404ull) {
                        x += 7;
                        continue;
                    }
                }
                if (st[i - 1] <= 3 || st[i + 1] <= 3 || st[i - w] <= 3 || st[i + w] <= 3)
                    rows[y].push_back(static_cast<int32_t>(i)), ++pending;
            }
        }
    }
    return true;
}
// ---- Projector gamma ---------------------------------------------------------------------------
// A 3-step phase seen through an uncompensated projector response v^γ is bent by a known odd
// function of the phase, about −a(γ)·sin 3θ (kernels::phaseThroughGamma; a = 0.29 rad at
// γ = 2.2, ±21 px of a 456 px period). Spatial unwrapping keeps the bend: a ripple of three
// cycles per fringe on every smooth surface, which kernels::rippleGamma measures (no
// single-group consistency exists to measure it by, as the temporal chains do).
constexpr int kRippleStep = 8;  // d, camera pixels
constexpr int kRippleBlock = 64;  // px, for the estimate's standard error

// Unwrapped pixels of every 16th row and 8th column whose neighbours d to each side are
// unwrapped too and within half a cycle (no depth edge between them); the reference phase is
// the pixel's on the next row.
std::vector<kernels::RippleSample> rippleSample(const float* U, const uchar* st, int w, int h) {
    std::vector<kernels::RippleSample> s;
    const int d = kRippleStep, blocksPerRow = w / kRippleBlock + 1;
    for (int y = 8; y < h; y += 16) {
        const long r = static_cast<long>(y) * w;
        for (int x = d; x + d < w; x += 8) {
            if (st[r + x] != kDone || st[r + x - d] != kDone || st[r + x + d] != kDone || st[r + w + x] != kDone)
                continue;
            const float um = U[r + x - d], u0 = U[r + x], up = U[r + x + d], ref = U[r + w + x];
            if (std::fabs(up - um) > 0.5f || std::fabs(ref - u0) > 0.25f) continue;
            s.push_back({um, u0, up, ref, (y / kRippleBlock) * blocksPerRow + x / kRippleBlock});
        }
    }
    return s;
}

// mask &= shading ≥ 0.6 · max(shading of the 4-neighbours), on the inner pixels of a row (see
// decodeAxis).
SL_SIMD_INLINE void maskMixedRowBody(const uchar* __restrict up, const uchar* __restrict row,
                                     const uchar* __restrict dn, int w, uchar* __restrict mask) {
    for (int x = 1; x < w - 1; ++x) {
        const uint16_t mx = std::max(std::max(up[x], dn[x]), std::max(row[x - 1], row[x + 1]));
        mask[x] = uint16_t(10 * row[x]) < uint16_t(6 * mx) ? 0 : mask[x];
    }
}
SL_SIMD_DISPATCH(void, maskMixedRow, (const uchar* up, const uchar* row, const uchar* dn, int w, uchar* mask),
                 (up, row, dn, w, mask))
}  // namespace

AxisMaps PhaseShift3UnwrapDecoder::decodeAxis(const cv::Mat* frames, const CodecAxis& a) const {
    const double period = double(a.length) / PhaseShift3UnwrapEncoder::kPeriods;
    PhaseChainOptions o;
    o.shadingScale = 3.0f;
    o.minAmplitude = 25.0f / 3.0f;
    // Wrapped phase, shading and modulation mask from the shared kernel: one group of "period"
    // 1, so the coordinate is the wrapped phase in cycles, φ/2π, which the fill then unwraps in
    // place (the chain's screen-edge test cannot fire on a coordinate below 1).
    AxisMaps m = decodePhaseChain(frames, {{0, kernels::StepWeights::uniform(3), 1.0}}, a, o);
    const int w = m.coord.cols, h = m.coord.rows;
    const long P = static_cast<long>(w) * h;
    // The outermost pixel ring is dropped, so every valid pixel has four in-image neighbours
    // and the fill needs no bounds checks.
    m.mask.row(0).setTo(0);
    m.mask.row(h - 1).setTo(0);
    m.mask.col(0).setTo(0);
    m.mask.col(w - 1).setTo(0);
    // Mixed pixels. A pixel on a depth edge sees both surfaces; its phasor is their weighted sum,
    // whose phase lies on the short arc between theirs and whose modulation drops to
    // cos(Δ/2) of theirs at an even mix. Along an edge the mix varies, so a column of such pixels
    // is a ramp of small steps from one surface's phase to the other's: the fill would cross the
    // edge by the short arc, which is a period wrong whenever the true step exceeds half a period.
    // A pixel whose modulation is below 0.6 of its brightest 4-neighbour's is masked; that cuts
    // the ramp wherever Δ > 106°. (Below that the fill's own step limit, π/4, stops direct
    // crossings, and ramps between steps of 45–106° remain ambiguous.)
    for (int y = 1; y < h - 1; ++y)
        maskMixedRow(m.shading.ptr<uchar>(y - 1), m.shading.ptr<uchar>(y), m.shading.ptr<uchar>(y + 1), w,
                     m.mask.ptr<uchar>(y));
    const uchar* valid = m.mask.ptr<uchar>();
    float* coord = m.coord.ptr<float>();  // continuous (freshly allocated); cycles

    Scratch& sc = scratch();
    sc.state.resize(P);
    uchar* st = sc.state.data();
    // Quality (cycles, lower is better; 0.5 on the ring and at masked pixels).
    sc.jump.resize(P);
    int8_t* jump = sc.jump.data();  // read only inside level-0 runs, which the ring bounds
    std::fill(st, st + w, kMasked), std::fill(st + P - w, st + P, kMasked);
    // Quality of one row into q (w values; the ring columns are set here), by the hand-written
    // kernel, whose levels and jumps go to a scratch row.
    std::vector<uchar> levelScratch(w);
    std::vector<int8_t> jumpScratch(w);
    auto quality = [&](int y, float* q) {
        const long r = static_cast<long>(y) * w;
        qualityLevelRow(coord + r, coord + r - w, coord + r + w, valid + r, valid + r - w, valid + r + w, w, q,
                        0.f, 0.f, 0.f, levelScratch.data(), jumpScratch.data());
        q[0] = q[w - 1] = 0.5f;
    };
    // Levels at mean, +1σ, +2σ of the valid pixels' quality, from every 8th row (kSample), but
    // not below a quarter, three eighths and half of the step limit: pixels whose largest
    // difference is that far below the limit cannot be the site of an unwrapping decision
    // (the unwrapped result does not depend on their order), so a clean surface is not split
    // into noise-driven fragments, which would only cost time. The sampled rows also choose
    // the seed's block.
    constexpr int kSample = kBlock / 2;
    const int sampled = h > 2 ? (h - 2 + kSample - 1) / kSample : 0;  // rows 1, 1 + kSample, ...
    sc.qual.resize(static_cast<size_t>(sampled + kBlock) * w);
    float* qs = sc.qual.data();  // sampled rows, then kBlock rows for the seed block
    double s1 = 0, s2 = 0;
    long cnt = 0;
    for (int i = 0; i < sampled; ++i) {
        const int y = 1 + i * kSample;
        float* q = qs + static_cast<long>(i) * w;
        quality(y, q);
        const uchar* v = valid + static_cast<long>(y) * w;
        for (int x = 1; x < w - 1; ++x)
            if (v[x]) s1 += q[x], s2 += double(q[x]) * q[x], ++cnt;
    }
    const double mean = cnt ? s1 / cnt : 0.0, sd = cnt ? std::sqrt(std::max(0.0, s2 / cnt - mean * mean)) : 0.0;
    const float t0 = std::max(float(mean), 0.25f * kMaxStep), t1 = std::max(float(mean + sd), 0.375f * kMaxStep),
                t2 = std::max(float(mean + 2 * sd), 0.5f * kMaxStep);
    {
        std::vector<float> q(w);
        for (int y = 1; y < h - 1; ++y) {
            const long r = static_cast<long>(y) * w;
            qualityLevelRow(coord + r, coord + r - w, coord + r + w, valid + r, valid + r - w, valid + r + w, w,
                            q.data(), t0, t1, t2, st + r, jump + r);
            st[r] = st[r + w - 1] = kMasked;
        }
    }

    // Seed: the best-quality valid pixel of the 16x16 block with the best mean quality over the
    // sampled rows (masked pixels count as the worst quality, so the block lies inside a good
    // region).
    long seed = -1;
    if (sampled > 0) {
        const int bw = (w + kBlock - 1) / kBlock;
        std::vector<float> blockSum(bw);
        float bestMean = 1e9f;
        int bestBx = -1, bestBy = -1;
        for (int i0 = 0; i0 < sampled; i0 += kBlock / kSample) {
            const int i1 = std::min(sampled, i0 + kBlock / kSample);
            std::fill(blockSum.begin(), blockSum.end(), 0.f);
            for (int i = i0; i < i1; ++i) {
                const float* q = qs + static_cast<long>(i) * w;
                for (int bx = 0; bx < bw; ++bx) {
                    const int x0 = bx * kBlock, x1 = std::min(w, x0 + kBlock);
                    float part[4] = {0.f, 0.f, 0.f, 0.f};  // four chains: the compiler keeps the order
                    int x = x0;
                    for (; x + 4 <= x1; x += 4)
                        for (int k = 0; k < 4; ++k) part[k] += q[x + k];
                    for (; x < x1; ++x) part[0] += q[x];
                    blockSum[bx] += (part[0] + part[1]) + (part[2] + part[3]);
                }
            }
            for (int bx = 0; bx < bw; ++bx) {
                const int x0 = bx * kBlock, x1 = std::min(w, x0 + kBlock);
                const float m = blockSum[bx] / float((x1 - x0) * (i1 - i0));
                if (m < bestMean) bestMean = m, bestBx = bx, bestBy = 1 + i0 * kSample;
            }
        }
        float bestQ = 1e9f;
        float* q = qs + static_cast<long>(sampled) * w;
        for (int y = bestBy; y < std::min(h - 1, bestBy + kBlock); ++y) {
            quality(y, q);
            for (int x = bestBx * kBlock; x < std::min(w, (bestBx + 1) * kBlock); ++x) {
                const long i = static_cast<long>(y) * w + x;
                if (valid[i] && q[x] < bestQ) bestQ = q[x], seed = i;
            }
        }
    }
    const auto& ref = ref_[a.vertical ? 1 : 0];
    // With a reference, the fill starts there, so its whole region is absolute.
    // A masked reference pixel is replaced by the nearest valid one within 5 px (the period
    // choice below tolerates the small coordinate change).
    cv::Point refSeed(-1, -1);
    if (ref) {
        int bestD = 1 << 30;
        for (int dy = -5; dy <= 5; ++dy)
            for (int dx = -5; dx <= 5; ++dx) {
                const cv::Point q = ref->pixel + cv::Point(dx, dy);
                if (!q.inside(cv::Rect(0, 0, w, h)) || !valid[static_cast<long>(q.y) * w + q.x]) continue;
                if (dx * dx + dy * dy < bestD) bestD = dx * dx + dy * dy, refSeed = q;
            }
        if (refSeed.x >= 0) seed = static_cast<long>(refSeed.y) * w + refSeed.x;
    }

    // Multilevel fill: level by level, every pixel reachable from the unwrapped region through
    // pixels of this or a better level is unwrapped from the neighbour that reached it first;
    // a worse pixel gets its value from that neighbour too but waits in its level's list.
    // Within a level the order is free, so the fill works on row spans (scan-line fill, as in
    // the reference): a seed is extended left and right along its row as far as the level and
    // the step limit allow, then the rows above and below the span are scanned and one new
    // seed is pushed per run of reachable pixels (the rest of the run is reached by that
    // seed's own extension). Memory is read almost sequentially. The unwrapped phase (cycles)
    // is written over `coord`.
    float* U = coord;
    // Period offset of the pixels in state `label` (rows y0..y1): coordinate = (U + k)·p.
    // hist[b]: pixels whose unwrapped cycle count floors to b; offset k puts b + k in [0, 4).
    // Every 4th row is binned (the choice is a majority vote over the whole region; all rows
    // when those hold none of its pixels), per row into a scratch row, counted in four
    // interleaved tables. `candidates`: the offsets that keep (within 1 %) the most pixels
    // inside the screen; of them `k` is the one that centres the pixels on it (an object narrower
    // than the screen fits at several offsets, and a rig is set up with the object in the middle
    // of the projected image). `inside`: the share of the pixels that k keeps on the screen.
    struct Offset {
        int k = 0, candidates = 0;
        double inside = 0;
    };
    std::vector<uchar> bins(w);
    auto chooseOffset = [&](uchar label, int y0, int y1) {
        long hist[128] = {0};
        for (int stride : {4, 1}) {
            long h4[4][128] = {};
            for (int y = y0; y <= y1; y += stride) {
                const long r = static_cast<long>(y) * w;
                bin(U + r, st + r, w, label, bins.data());
                int x = 0;
                for (; x + 4 <= w; x += 4)
                    ++h4[0][bins[x]], ++h4[1][bins[x + 1]], ++h4[2][bins[x + 2]], ++h4[3][bins[x + 3]];
                for (; x < w; ++x) ++h4[0][bins[x]];
            }
            long total = 0;
            for (int b = 0; b < 127; ++b) total += hist[b] = h4[0][b] + h4[1][b] + h4[2][b] + h4[3][b];
            if (total > 0) break;
        }
        long counts[64] = {0};
        const int kMin = -32;
        for (int c = 0; c < 64; ++c) {
            const int k = c + kMin;
            for (int b = -k; b < PhaseShift3UnwrapEncoder::kPeriods - k; ++b)
                if (b + 64 >= 0 && b + 64 < 128) counts[c] += hist[b + 64];
        }
        long bestCount = 0, total = 0;
        double cycles = 0;  // sum of the pixels' cycle counts (bin centres)
        for (int c = 0; c < 64; ++c) bestCount = std::max(bestCount, counts[c]);
        for (int b = 0; b < 127; ++b) total += hist[b], cycles += hist[b] * (b - 64 + 0.5);
        const double meanCycles = total > 0 ? cycles / total : 0.0;
        Offset o;
        double bestOff = 1e30;
        for (int c = 0; c < 64; ++c) {
            if (100 * counts[c] < 99 * bestCount) continue;
            ++o.candidates;
            const double off = std::abs(meanCycles + (c + kMin) - 0.5 * PhaseShift3UnwrapEncoder::kPeriods);
            if (off < bestOff) bestOff = off, o.k = c + kMin;
        }
        o.inside = total > 0 ? double(bestCount) / total : 0.0;
        return o;
    };
    int bestK = 0;
    if (seed >= 0) {
        // Seeds wait in per-row lists; rows are processed in alternating downward and upward
        // sweeps (a seed's scans feed the rows above and below), so the fill moves through the
        // image in memory order instead of jumping between rows, until no seed is left.
        auto& rows = sc.rowSeeds;
        rows.resize(h);
        for (auto& r : rows) r.clear();
        for (auto& d : sc.deferred) d.clear();
        long pending = 0;
        int yLo = h, yHi = -1;  // the rows the region being filled touches
        auto fill = [&](uchar done) {
            for (int level = 0; level < 4; ++level) {
                for (const int32_t j : sc.deferred[level]) {
                    st[j] = done;
                    rows[j / w].push_back(j), ++pending;
                    yLo = std::min(yLo, j / w), yHi = std::max(yHi, j / w);
                }
                sc.deferred[level].clear();  // a level defers only to worse levels
                const FillLevel f{st, U, w, level, sc.deferred, done};
                auto processRow = [&](int y) {
                    if (rows[y].empty()) return;
                    yLo = std::min(yLo, y - 1), yHi = std::max(yHi, y + 1);
                    pending -= static_cast<long>(rows[y].size());
                    pending += fillRow(f, rows[y], rows[y - 1], rows[y + 1]);
                };
                while (pending > 0) {
                    for (int y = 1; y < h - 1; ++y) processRow(y);
                    for (int y = h - 2; y >= 1 && pending > 0; --y) processRow(y);
                }
            }
        };
        const int32_t s = static_cast<int32_t>(seed);
        // The largest level-0 component, or the reference's; else the best block's pixel alone.
        const bool runs = t0 <= kMaxStep && buildLevelZeroRuns(U, sc.jump.data(), st, w, h, sc.runs);
        RunSet& rs = sc.runs;
        // The root run of the first region when it is the largest (with a reference, the seed's).
        const int32_t first =
            runs && !ref ? static_cast<int32_t>(std::max_element(rs.size.begin(), rs.size.end()) - rs.size.begin())
                         : -1;
        if (!runs || !markComponent(U, st, w, ref ? s : -1, first, kDone, rs, rows, pending, yLo, yHi)) {
            st[s] = kDone;  // U is coord: the seed keeps its wrapped phase
            rows[s / w].push_back(s), ++pending;
        }
        fill(kDone);
        if (ref) {
            const cv::Point p = refSeed;
            if (p.x < 0 || st[static_cast<long>(p.y) * w + p.x] != kDone)
                throw CodecError("PhaseShift3Unwrap: the reference pixel (" + std::to_string(ref->pixel.x) + ", " +
                                 std::to_string(ref->pixel.y) + ") has no valid pixel within 5 px");
            bestK = static_cast<int>(std::lround(ref->coordinate / period - U[static_cast<long>(p.y) * w + p.x]));
        } else {
            bestK = chooseOffset(kDone, 1, h - 1).k;
        }
        // Further regions: surfaces the fill cannot reach (an object in front of a wall, cut off
        // by steps above π/4 all round), largest first, each unwrapped by its own fill. Their
        // offsets are independent of the first region's, so only the screen can place them: a
        // region is kept when a single offset keeps (within 1 %) the most of its pixels on the
        // screen and that offset keeps at least 98 % of them, i.e. when it spans more than three
        // of the four periods; a narrower one fits at several offsets and is masked rather than
        // guessed. Only components of at least 1 % of the frame whose level-0 runs already span
        // 2.9 periods are tried (the fill seldom widens a region by more, and a region that stays
        // narrower costs a fill for nothing).
        if (runs) {
            const long minRegion = P / 100;
            std::vector<int32_t> cand;
            for (int32_t b = 0; b < static_cast<int32_t>(rs.size.size()); ++b)
                if (rs.size[b] >= minRegion && rs.hi[b] - rs.lo[b] >= 2.9f) cand.push_back(b);
            std::sort(cand.begin(), cand.end(), [&](int32_t x, int32_t y) { return rs.size[x] > rs.size[y]; });
            constexpr int kMaxRegions = 16;
            for (int i = 0; i < static_cast<int>(cand.size()) && i < kMaxRegions; ++i) {
                const int32_t root = cand[i];
                const int ry = runRow(rs, root);
                if (st[static_cast<long>(ry) * w + rs.x0[root]] != 0) continue;  // already reached
                const uchar label = regionState(i);
                yLo = h, yHi = -1;
                markComponent(U, st, w, -1, root, label, rs, rows, pending, yLo, yHi);
                fill(label);
                yLo = std::max(1, yLo), yHi = std::min(h - 2, yHi);
                const Offset o = chooseOffset(label, yLo, yHi);
                const bool keep = o.candidates == 1 && o.inside >= 0.98;
                if (!keep) continue;  // its state is not kDone: finish masks it
                const float shift = static_cast<float>(o.k - bestK);  // finish adds bestK to all
                for (int y = yLo; y <= yHi; ++y) {
                    const long r = static_cast<long>(y) * w;
                    for (int x = 0; x < w; ++x) {
                        const bool in = st[r + x] == label;
                        U[r + x] += in ? shift : 0.f;
                        st[r + x] = in ? kDone : st[r + x];
                    }
                }
            }
        }
    }
    // An uncompensated projector γ: the unwrapped phase is corrected for its bend.
    {
        const kernels::GammaPhaseCorrection& corr = kernels::GammaPhaseCorrection::shared(
            kernels::rippleGamma(rippleSample(U, st, w, h), kernels::PhaseFormula::ThreeStep));
        if (corr.active()) {
            std::vector<float> row(w), tmp(w);
            for (int y = 1; y < h - 1; ++y) {
                float* u = U + static_cast<long>(y) * w;
                std::copy(u, u + w, row.begin());
                kernels::bendCorrect(corr, row.data(), w, tmp.data());
                const uchar* sr = st + static_cast<long>(y) * w;
                for (int x = 0; x < w; ++x)
                    if (sr[x] == kDone) u[x] = row[x];
            }
        }
    }
    const float k = static_cast<float>(bestK), pf = static_cast<float>(period);
    finish(U, st, static_cast<int>(P), k, pf, coord, m.mask.ptr<uchar>());
    return m;
}

SL_REGISTER_CODEC("PhaseShift3Unwrap", "3-step phase shift, 4 periods, spatial unwrapping", 3,
                  false, PhaseShift3UnwrapEncoder, PhaseShift3UnwrapDecoder);

}  // namespace sl
