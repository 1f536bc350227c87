#include "core/triangulation/triangulator.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <cmath>
#include <limits>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>

#include "core/error.h"
#include "core/util/simd_dispatch.h"

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#include <immintrin.h>
#endif

namespace sl {

int PointCloud::countValid() const {
    int n = 0;
    for (int y = 0; y < xyz.rows; ++y) {
        const cv::Vec3f* p = xyz.ptr<cv::Vec3f>(y);
        for (int x = 0; x < xyz.cols; ++x) n += std::isfinite(p[x][2]) ? 1 : 0;
    }
    return n;
}

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// A projector pixel coordinate c (column for rows=0, row for rows=1) defines the plane
// P_rows - c * P_2 through the projector centre. For the camera ray X = lambda * d with
// d = (dx, dy, 1): lambda = -(a3 + c*b3) / (a.d + c * b.d).
struct PlaneCoeffs {
    float a0, a1, a2, a3;  // P_row
    float b0, b1, b2, b3;  // -P_2
};

PlaneCoeffs planeCoeffs(const cv::Matx34d& P, int row) {
    return {static_cast<float>(P(row, 0)),  static_cast<float>(P(row, 1)),
            static_cast<float>(P(row, 2)),  static_cast<float>(P(row, 3)),
            static_cast<float>(-P(2, 0)),   static_cast<float>(-P(2, 1)),
            static_cast<float>(-P(2, 2)),   static_cast<float>(-P(2, 3))};
}

SL_SIMD_INLINE void planeRowBody(const float* __restrict rays, const float* __restrict coord,
              const uchar* __restrict mask, int n, PlaneCoeffs k, float zmin, float zmax,
              float* __restrict out) {
    for (int x = 0; x < n; ++x) {
        const float dx = rays[2 * x], dy = rays[2 * x + 1];
        const float c = coord[x];
        const float den = (k.a0 * dx + k.a1 * dy + k.a2) + c * (k.b0 * dx + k.b1 * dy + k.b2);
        const float z = -(k.a3 + c * k.b3) / den;
        const bool ok = (mask[x] != 0) & (z > zmin) & (z < zmax);  // false for NaN too
        out[3 * x] = ok ? z * dx : kNaN;
        out[3 * x + 1] = ok ? z * dy : kNaN;
        out[3 * x + 2] = ok ? z : kNaN;
    }
}
SL_SIMD_DISPATCH(void, planeRow, (const float* rays, const float* coord, const uchar* mask, int n, PlaneCoeffs k, float zmin, float zmax, float* out), (rays, coord, mask, n, k, zmin, zmax, out))

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
// Eight points (X, Y, Z) interleaved by in-lane shuffles and written with non-temporal stores
// to a 32-byte aligned `o`.
__attribute__((target("avx2,fma"), always_inline)) inline void storeInterleaved256(__m256 X, __m256 Y, __m256 Z,
                                                                                   float* o) {
    // x0 x2 y0 y2 | x4 x6 y4 y6,  y1 y3 z1 z3 | y5 y7 z5 z7,  z0 z2 x1 x3 | z4 z6 x5 x7
    const __m256 xy = _mm256_shuffle_ps(X, Y, _MM_SHUFFLE(2, 0, 2, 0));
    const __m256 yz = _mm256_shuffle_ps(Y, Z, _MM_SHUFFLE(3, 1, 3, 1));
    const __m256 zx = _mm256_shuffle_ps(Z, X, _MM_SHUFFLE(3, 1, 2, 0));
    // x0 y0 z0 x1 | x4 y4 z4 x5,  y1 z1 x2 y2 | y5 z5 x6 y6,  z2 x3 y3 z3 | z6 x7 y7 z7
    const __m256 p03 = _mm256_shuffle_ps(xy, zx, _MM_SHUFFLE(2, 0, 2, 0));
    const __m256 p14 = _mm256_shuffle_ps(yz, xy, _MM_SHUFFLE(3, 1, 2, 0));
    const __m256 p25 = _mm256_shuffle_ps(zx, yz, _MM_SHUFFLE(3, 1, 3, 1));
    _mm256_stream_ps(o, _mm256_permute2f128_ps(p03, p14, 0x20));
    _mm256_stream_ps(o + 8, _mm256_permute2f128_ps(p25, p03, 0x30));
    _mm256_stream_ps(o + 16, _mm256_permute2f128_ps(p14, p25, 0x31));
}

// The plane's coefficients and the depth limits, broadcast for the AVX2 row kernels.
struct Plane256 {
    __m256 a0, a1, a2, a3, b0, b1, b2, b3, lo, hi, nan;
};
__attribute__((target("avx2,fma"), always_inline)) inline Plane256 plane256(const PlaneCoeffs& k, float zmin,
                                                                            float zmax) {
    return {_mm256_set1_ps(k.a0), _mm256_set1_ps(k.a1), _mm256_set1_ps(k.a2), _mm256_set1_ps(k.a3),
            _mm256_set1_ps(k.b0), _mm256_set1_ps(k.b1), _mm256_set1_ps(k.b2), _mm256_set1_ps(k.b3),
            _mm256_set1_ps(zmin), _mm256_set1_ps(zmax), _mm256_set1_ps(kNaN)};
}
// Eight points of planeRowBody from their rays, streamed to a 32-byte aligned `out`.
__attribute__((target("avx2,fma"), always_inline)) inline void planePoints256(const Plane256& k, __m256 dx,
                                                                              __m256 dy, const float* coord,
                                                                              const uchar* mask, float* out) {
    const __m256 c = _mm256_loadu_ps(coord);
    const __m256 den = _mm256_fmadd_ps(c, _mm256_fmadd_ps(k.b0, dx, _mm256_fmadd_ps(k.b1, dy, k.b2)),
                                       _mm256_fmadd_ps(k.a0, dx, _mm256_fmadd_ps(k.a1, dy, k.a2)));
    const __m256 z = _mm256_div_ps(_mm256_fnmsub_ps(c, k.b3, k.a3), den);  // −(a3 + c·b3) / den
    const __m128i m8 = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(mask));
    const __m256 set = _mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_cvtepu8_epi32(m8), _mm256_setzero_si256()));
    const __m256 ok = _mm256_and_ps(set, _mm256_and_ps(_mm256_cmp_ps(z, k.lo, _CMP_GT_OQ),
                                                       _mm256_cmp_ps(z, k.hi, _CMP_LT_OQ)));
    // NaN depth where invalid: the products carry it into x and y.
    const __m256 zn = _mm256_blendv_ps(k.nan, z, ok);
    storeInterleaved256(_mm256_mul_ps(zn, dx), _mm256_mul_ps(zn, dy), zn, out);
}

// planeRow for AVX2 + FMA with the points written by non-temporal stores (see the AVX-512
// kernel below): 8 pixels per step, interleaved into three x, y, z vectors by in-lane shuffles.
__attribute__((target("avx2,fma"))) void planeRowStreaming256(const float* rays, const float* coord,
                                                             const uchar* mask, int n, PlaneCoeffs k,
                                                             float zmin, float zmax, float* out) {
    int x = 0;
    while (x < n && (reinterpret_cast<uintptr_t>(out + 3 * x) & 31u) != 0) ++x;
    planeRowBody(rays, coord, mask, x, k, zmin, zmax, out);
    const Plane256 p = plane256(k, zmin, zmax);
    for (; x + 8 <= n; x += 8) {
        const __m256 r0 = _mm256_loadu_ps(rays + 2 * x), r1 = _mm256_loadu_ps(rays + 2 * x + 8);
        // shuffle_ps gives pixels 0 1 4 5 | 2 3 6 7; the 64-bit permute restores the order.
        const __m256 dx = _mm256_castpd_ps(_mm256_permute4x64_pd(
            _mm256_castps_pd(_mm256_shuffle_ps(r0, r1, _MM_SHUFFLE(2, 0, 2, 0))), _MM_SHUFFLE(3, 1, 2, 0)));
        const __m256 dy = _mm256_castpd_ps(_mm256_permute4x64_pd(
            _mm256_castps_pd(_mm256_shuffle_ps(r0, r1, _MM_SHUFFLE(3, 1, 3, 1))), _MM_SHUFFLE(3, 1, 2, 0)));
        planePoints256(p, dx, dy, coord + x, mask + x, out + 3 * x);
    }
    _mm_sfence();  // the points are read by other threads once the row loop has joined
    planeRowBody(rays + 2 * x, coord + x, mask + x, n - x, k, zmin, zmax, out + 3 * x);
}

// Rays from knots: the AVX2 kernel's rays are interpolated linearly along the row between
// exact rays every kRayKnotStep pixels (knot j at x = j·step), which cuts the ray traffic, a
// third of what triangulation reads, by that factor. The Triangulator uses it only where the
// interpolation error of the calibration's undistortion is below kRayKnotTolerance at every
// pixel (always for a distortion-free camera, checked once at construction).
constexpr int kRayKnotStep = 8;
// Normalised units, i.e. 0.5 µm across the ray at 500 mm: far below any decoder's noise. The
// bundled real calibration interpolates to 2.7e-7 at this step.
constexpr double kRayKnotTolerance = 1e-6;

__attribute__((target("avx2,fma"))) void raysFromKnots256(const float* knots, int n, float* dx, float* dy) {
    static_assert(kRayKnotStep == 8, "one AVX2 vector per knot interval");
    const __m256 ramp = _mm256_setr_ps(0.f, 0.125f, 0.25f, 0.375f, 0.5f, 0.625f, 0.75f, 0.875f);
    for (int j = 0, x = 0; x < n; ++j, x += 8) {
        const __m256 x0 = _mm256_set1_ps(knots[2 * j]), y0 = _mm256_set1_ps(knots[2 * j + 1]);
        const __m256 x1 = _mm256_set1_ps(knots[2 * j + 2]), y1 = _mm256_set1_ps(knots[2 * j + 3]);
        _mm256_storeu_ps(dx + x, _mm256_fmadd_ps(ramp, _mm256_sub_ps(x1, x0), x0));
        _mm256_storeu_ps(dy + x, _mm256_fmadd_ps(ramp, _mm256_sub_ps(y1, y0), y0));
    }
}

// planeRowStreaming256 with the rays interpolated from the row's knots. When the first
// 32-byte aligned point starts a knot interval (always for rows of a multiple of 8 points) the
// rays of each 8-pixel block are made in registers; otherwise, and for the unaligned head and
// the tail, through the dx / dy scratch rows (padded to a multiple of 8).
__attribute__((target("avx2,fma"))) void planeRowKnots256(const float* knots, const float* coord, const uchar* mask,
                                                          int n, PlaneCoeffs k, float zmin, float zmax, float* out,
                                                          float* dxs, float* dys) {
    int head = 0;
    while (head < n && (reinterpret_cast<uintptr_t>(out + 3 * head) & 31u) != 0) ++head;
    const bool inRegisters = head % kRayKnotStep == 0;
    if (inRegisters) {  // only the head and the tail need scratch rays
        const int tail = head + (n - head) / 8 * 8;
        if (head > 0) raysFromKnots256(knots, head, dxs, dys);
        if (tail < n)
            raysFromKnots256(knots + 2 * (tail / kRayKnotStep), n - tail, dxs + tail, dys + tail);
    } else {
        raysFromKnots256(knots, n, dxs, dys);
    }
    int x = 0;
    for (; x < head; ++x) {
        const float r[2] = {dxs[x], dys[x]};
        planeRowBody(r, coord + x, mask + x, 1, k, zmin, zmax, out + 3 * x);
    }
    const Plane256 p = plane256(k, zmin, zmax);
    if (inRegisters) {
        const __m256 ramp = _mm256_setr_ps(0.f, 0.125f, 0.25f, 0.375f, 0.5f, 0.625f, 0.75f, 0.875f);
        for (; x + 8 <= n; x += 8) {
            const float* kn = knots + x / 4;  // knot x/8 and the next: (x, y) pairs
            const __m256 x0 = _mm256_broadcast_ss(kn), y0 = _mm256_broadcast_ss(kn + 1);
            const __m256 dx = _mm256_fmadd_ps(ramp, _mm256_sub_ps(_mm256_broadcast_ss(kn + 2), x0), x0);
            const __m256 dy = _mm256_fmadd_ps(ramp, _mm256_sub_ps(_mm256_broadcast_ss(kn + 3), y0), y0);
            planePoints256(p, dx, dy, coord + x, mask + x, out + 3 * x);
        }
    } else {
        for (; x + 8 <= n; x += 8)
            planePoints256(p, _mm256_loadu_ps(dxs + x), _mm256_loadu_ps(dys + x), coord + x, mask + x, out + 3 * x);
    }
    _mm_sfence();  // the points are read by other threads once the row loop has joined
    for (; x < n; ++x) {
        const float r[2] = {dxs[x], dys[x]};
        planeRowBody(r, coord + x, mask + x, 1, k, zmin, zmax, out + 3 * x);
    }
}

// planeRow for AVX-512 with the points written by non-temporal stores: a frame's cloud is tens
// of MB that triangulation never reads back, and streaming it skips the read-for-ownership of
// every cache line (a third of the row's memory traffic). 16 pixels per step; the pixels before
// the first 64-byte aligned point and the tail take the scalar body.
__attribute__((target("avx512f,avx512dq,avx512bw,avx512vl,fma"))) void planeRowStreaming512(
    const float* rays, const float* coord, const uchar* mask, int n, PlaneCoeffs k, float zmin, float zmax,
    float* out) {
    int x = 0;
    while (x < n && (reinterpret_cast<uintptr_t>(out + 3 * x) & 63u) != 0) ++x;
    planeRowBody(rays, coord, mask, x, k, zmin, zmax, out);
    alignas(64) static const int evenIdx[16] = {0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30};
    alignas(64) static const int oddIdx[16] = {1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31};
    // Output vector v, lane j holds element e = 16v + j = 3p + c: component c of pixel p. Step 1
    // takes x (c = 0) or y (c = 1) from the two-source permute of X and Y, step 2 inserts z.
    alignas(64) static const auto xyIdx = [] {
        std::array<std::array<int, 16>, 3> t{};
        for (int v = 0; v < 3; ++v)
            for (int j = 0; j < 16; ++j) {
                const int e = 16 * v + j, p = e / 3, c = e % 3;
                t[v][j] = c == 0 ? p : c == 1 ? 16 + p : 0;
            }
        return t;
    }();
    alignas(64) static const auto zIdx = [] {
        std::array<std::array<int, 16>, 3> t{};
        for (int v = 0; v < 3; ++v)
            for (int j = 0; j < 16; ++j) {
                const int e = 16 * v + j, p = e / 3, c = e % 3;
                t[v][j] = c == 2 ? 16 + p : j;
            }
        return t;
    }();
    const __m512i ie = _mm512_load_si512(evenIdx), io = _mm512_load_si512(oddIdx);
    const __m512 a0 = _mm512_set1_ps(k.a0), a1 = _mm512_set1_ps(k.a1), a2 = _mm512_set1_ps(k.a2),
                 a3 = _mm512_set1_ps(k.a3), b0 = _mm512_set1_ps(k.b0), b1 = _mm512_set1_ps(k.b1),
                 b2 = _mm512_set1_ps(k.b2), b3 = _mm512_set1_ps(k.b3), lo = _mm512_set1_ps(zmin),
                 hi = _mm512_set1_ps(zmax), nan = _mm512_set1_ps(kNaN);
    __m512i ixy[3], iz[3];
    for (int v = 0; v < 3; ++v) ixy[v] = _mm512_loadu_si512(xyIdx[v].data()), iz[v] = _mm512_loadu_si512(zIdx[v].data());
    for (; x + 16 <= n; x += 16) {
        const __m512 r0 = _mm512_loadu_ps(rays + 2 * x), r1 = _mm512_loadu_ps(rays + 2 * x + 16);
        const __m512 dx = _mm512_permutex2var_ps(r0, ie, r1), dy = _mm512_permutex2var_ps(r0, io, r1);
        const __m512 c = _mm512_loadu_ps(coord + x);
        const __m512 den = _mm512_fmadd_ps(
            c, _mm512_fmadd_ps(b0, dx, _mm512_fmadd_ps(b1, dy, b2)), _mm512_fmadd_ps(a0, dx, _mm512_fmadd_ps(a1, dy, a2)));
        const __m512 z = _mm512_div_ps(_mm512_fnmsub_ps(c, b3, a3), den);  // −(a3 + c·b3) / den
        const __m128i m8 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(mask + x));
        const __mmask16 ok = _mm_test_epi8_mask(m8, m8) &
                             _mm512_cmp_ps_mask(z, lo, _CMP_GT_OQ) & _mm512_cmp_ps_mask(z, hi, _CMP_LT_OQ);
        const __m512 X = _mm512_mask_blend_ps(ok, nan, _mm512_mul_ps(z, dx));
        const __m512 Y = _mm512_mask_blend_ps(ok, nan, _mm512_mul_ps(z, dy));
        const __m512 Z = _mm512_mask_blend_ps(ok, nan, z);
        float* o = out + 3 * x;
        for (int v = 0; v < 3; ++v)
            _mm512_stream_ps(o + 16 * v, _mm512_permutex2var_ps(_mm512_permutex2var_ps(X, ixy[v], Y), iz[v], Z));
    }
    _mm_sfence();  // the points are read by other threads once the row loop has joined
    planeRowBody(rays + 2 * x, coord + x, mask + x, n - x, k, zmin, zmax, out + 3 * x);
}
// The streaming planeRow at the widest level allowed.
void planeRowStreaming(const float* rays, const float* coord, const uchar* mask, int n, PlaneCoeffs k, float zmin,
                       float zmax, float* out) {
    const int level = simd::activeLevel();
    if (level >= static_cast<int>(simd::Level::Avx512))
        planeRowStreaming512(rays, coord, mask, n, k, zmin, zmax, out);
    else if (level >= static_cast<int>(simd::Level::Avx2))
        planeRowStreaming256(rays, coord, mask, n, k, zmin, zmax, out);
    else
        planeRow(rays, coord, mask, n, k, zmin, zmax, out);
}
// The AVX2 level with rays from knots (see raysFromKnots256); false at other levels, where the
// caller takes planeRowStreaming. dxs, dys: scratch of at least n rounded up to 8 floats.
bool planeRowFromKnots(const float* knots, const float* coord, const uchar* mask, int n, PlaneCoeffs k, float zmin,
                       float zmax, float* out, float* dxs, float* dys) {
    if (simd::activeLevel() != static_cast<int>(simd::Level::Avx2)) return false;
    planeRowKnots256(knots, coord, mask, n, k, zmin, zmax, out, dxs, dys);
    return true;
}
#else
constexpr int kRayKnotStep = 8;
constexpr double kRayKnotTolerance = 1e-6;
void planeRowStreaming(const float* rays, const float* coord, const uchar* mask, int n, PlaneCoeffs k, float zmin,
                       float zmax, float* out) {
    planeRow(rays, coord, mask, n, k, zmin, zmax, out);
}
bool planeRowFromKnots(const float*, const float*, const uchar*, int, PlaneCoeffs, float, float, float*, float*,
                       float*) {
    return false;
}
#endif

// Both directions: lambda minimising the squared distances of X = lambda*d to the two planes.
// The distance of the solution to either plane, converted to projector pixels, measures how
// far (up, vp) lies from the pixel's epipolar line; beyond maxEpipolar the point is rejected.
SL_SIMD_INLINE void twoPlaneRowBody(const float* __restrict rays, const float* __restrict up,
                 const float* __restrict vp, const uchar* __restrict mask, int n, PlaneCoeffs u,
                 PlaneCoeffs v, float fp, float maxEpipolar, float zmin, float zmax,
                 float* __restrict out) {
    for (int x = 0; x < n; ++x) {
        const float dx = rays[2 * x], dy = rays[2 * x + 1];
        const float cu = up[x], cvv = vp[x];
        const float nu0 = u.a0 + cu * u.b0, nu1 = u.a1 + cu * u.b1, nu2 = u.a2 + cu * u.b2;
        const float ou = u.a3 + cu * u.b3;
        const float nv0 = v.a0 + cvv * v.b0, nv1 = v.a1 + cvv * v.b1, nv2 = v.a2 + cvv * v.b2;
        const float ov = v.a3 + cvv * v.b3;
        const float su = nu0 * dx + nu1 * dy + nu2, sv = nv0 * dx + nv1 * dy + nv2;
        const float wu = 1.f / (nu0 * nu0 + nu1 * nu1 + nu2 * nu2);
        const float wv = 1.f / (nv0 * nv0 + nv1 * nv1 + nv2 * nv2);
        const float z = -(wu * su * ou + wv * sv * ov) / (wu * su * su + wv * sv * sv);
        // Squared plane distances (mm^2) and the projector depth of the point: one projector
        // pixel spans zp / fp mm there.
        const float ru = su * z + ou, rv = sv * z + ov;
        const float zp = -(z * (u.b0 * dx + u.b1 * dy + u.b2) + u.b3);
        const float lim = maxEpipolar * zp / fp;
        const float lim2 = lim * lim;
        const bool consistent = (ru * ru * wu < lim2) & (rv * rv * wv < lim2);
        const bool ok = (mask[x] != 0) & (z > zmin) & (z < zmax) & consistent;
        out[3 * x] = ok ? z * dx : kNaN;
        out[3 * x + 1] = ok ? z * dy : kNaN;
        out[3 * x + 2] = ok ? z : kNaN;
    }
}
SL_SIMD_DISPATCH(void, twoPlaneRow, (const float* rays, const float* up, const float* vp, const uchar* mask, int n, PlaneCoeffs u, PlaneCoeffs v, float fp, float maxEpipolar, float zmin, float zmax, float* out), (rays, up, vp, mask, n, u, v, fp, maxEpipolar, zmin, zmax, out))

// The projector (pose, intrinsics, Brown distortion) in single precision for the corrected row
// kernels below.
struct ProjectorModel {
    float r[9], t[3];       // Rp, Tp
    float fx, fy, cx, cy, s;
    float k1, k2, p1, p2, k3;
};

// Up-only (or, with kRow, vp-only) triangulation with projector-distortion correction, one
// fused pass over a row. The measured column u is a distorted projector coordinate: the point on
// the ray X = z·d is the one whose projection, distorted, has column u. Starting from the plane
// of u taken as ideal, each pass is a Newton step on z of f(z) = column(distort(project(z·d))) − u,
// with the exact derivative (the chain through the projection and the Brown model): quadratic
// convergence, two divisions per step and no inner undistortion loop. With kRow the same for the
// measured row v (`coord` holds it, `k` is the row plane). Branch-free over every pixel of the row
// (masked ones are computed and dropped), which vectorises; the pass count is a template
// parameter so that the pixel loop is the innermost loop.
template <int kPasses, bool kRadialOnly, bool kRow>
SL_SIMD_INLINE void correctedPlaneRowT(const float* __restrict rays, const float* __restrict coord,
                                       const uchar* __restrict mask, int n, const ProjectorModel& m,
                                       const PlaneCoeffs& k, float zmin, float zmax, float* __restrict out) {
    for (int i = 0; i < n; ++i) {
        const float X0 = rays[2 * i], X1 = rays[2 * i + 1], c0 = coord[i];
        const float a = k.a0 * X0 + k.a1 * X1 + k.a2, b = k.b0 * X0 + k.b1 * X1 + k.b2;
        float zi = -(k.a3 + c0 * k.b3) / (a + c0 * b);
        // The ray's direction in the projector frame: P(z) = A·z + t.
        const float A0 = m.r[0] * X0 + m.r[1] * X1 + m.r[2];
        const float A1 = m.r[3] * X0 + m.r[4] * X1 + m.r[5];
        const float A2 = m.r[6] * X0 + m.r[7] * X1 + m.r[8];
#pragma GCC unroll 4
        for (int pass = 0; pass < kPasses; ++pass) {
            const float ipz = 1.f / (A2 * zi + m.t[2]);
            const float xn = (A0 * zi + m.t[0]) * ipz, yn = (A1 * zi + m.t[1]) * ipz;
            const float dxn = (A0 - xn * A2) * ipz, dyn = (A1 - yn * A2) * ipz;  // d/dz
            const float r2 = xn * xn + yn * yn;
            const float rad = 1.f + r2 * (m.k1 + r2 * (m.k2 + r2 * m.k3));
            const float radp = m.k1 + r2 * (2.f * m.k2 + 3.f * m.k3 * r2);  // d rad / d r2
            float f, df;
            if (kRadialOnly && kRow) {
                const float yd = yn * rad;
                const float dyd = (rad + 2.f * yn * yn * radp) * dyn + 2.f * xn * yn * radp * dxn;
                f = m.fy * yd + m.cy - c0;
                df = m.fy * dyd;
            } else if (kRadialOnly) {
                // No tangential terms and no skew: only the column matters.
                const float xd = xn * rad;
                const float dxd = (rad + 2.f * xn * xn * radp) * dxn + 2.f * xn * yn * radp * dyn;
                f = m.fx * xd + m.cx - c0;
                df = m.fx * dxd;
            } else {
                const float xd = xn * rad + 2.f * m.p1 * xn * yn + m.p2 * (r2 + 2.f * xn * xn);
                const float yd = yn * rad + m.p1 * (r2 + 2.f * yn * yn) + 2.f * m.p2 * xn * yn;
                const float cross = 2.f * (xn * yn * radp + m.p1 * xn + m.p2 * yn);  // ∂xd/∂yn = ∂yd/∂xn
                const float xdx = rad + 2.f * xn * xn * radp + 2.f * m.p1 * yn + 6.f * m.p2 * xn;
                const float ydy = rad + 2.f * yn * yn * radp + 6.f * m.p1 * yn + 2.f * m.p2 * xn;
                const float dxd = xdx * dxn + cross * dyn, dyd = cross * dxn + ydy * dyn;
                f = kRow ? m.fy * yd + m.cy - c0 : m.fx * xd + m.s * yd + m.cx - c0;
                df = kRow ? m.fy * dyd : m.fx * dxd + m.s * dyd;
            }
            zi -= f / df;
        }
        const bool ok = (mask[i] != 0) & (zi > zmin) & (zi < zmax);  // false for NaN too
        out[3 * i] = ok ? zi * X0 : kNaN;
        out[3 * i + 1] = ok ? zi * X1 : kNaN;
        out[3 * i + 2] = ok ? zi : kNaN;
    }
}
template <bool kRadialOnly, bool kRow>
SL_SIMD_INLINE void correctedPlaneRowN(int passes, const float* rays, const float* coord, const uchar* mask, int n,
                                       const ProjectorModel& m, const PlaneCoeffs& k, float zmin, float zmax,
                                       float* out) {
    switch (passes) {
        case 1: return correctedPlaneRowT<1, kRadialOnly, kRow>(rays, coord, mask, n, m, k, zmin, zmax, out);
        case 2: return correctedPlaneRowT<2, kRadialOnly, kRow>(rays, coord, mask, n, m, k, zmin, zmax, out);
        case 3: return correctedPlaneRowT<3, kRadialOnly, kRow>(rays, coord, mask, n, m, k, zmin, zmax, out);
        case 4: return correctedPlaneRowT<4, kRadialOnly, kRow>(rays, coord, mask, n, m, k, zmin, zmax, out);
        default: return correctedPlaneRowT<5, kRadialOnly, kRow>(rays, coord, mask, n, m, k, zmin, zmax, out);
    }
}
// The row case takes two steps more: the plane of a measured row starts further from the
// solution (with the usual DLP offset the projector's normalised rows reach about 1, where the
// radial term bends them most), 141 mm against 26 mm on the test rig at k1 = −0.15, so Newton's
// quadratic phase begins a step later.
template <bool kRow>
SL_SIMD_INLINE void correctedPlaneRowAxis(int passes, const float* rays, const float* coord, const uchar* mask,
                                          int n, const ProjectorModel& m, const PlaneCoeffs& k, float zmin,
                                          float zmax, float* out) {
    if (kRow) passes += 2;
    if (m.p1 == 0.f && m.p2 == 0.f && m.s == 0.f)
        return correctedPlaneRowN<true, kRow>(passes, rays, coord, mask, n, m, k, zmin, zmax, out);
    correctedPlaneRowN<false, kRow>(passes, rays, coord, mask, n, m, k, zmin, zmax, out);
}
// `coord` is the measured column, or with `row` the measured row (k: that coordinate's plane).
SL_SIMD_INLINE void correctedPlaneRowBody(int passes, bool row, const float* rays, const float* coord,
                                          const uchar* mask, int n, const ProjectorModel& m, const PlaneCoeffs& k,
                                          float zmin, float zmax, float* out) {
    if (row) return correctedPlaneRowAxis<true>(passes, rays, coord, mask, n, m, k, zmin, zmax, out);
    correctedPlaneRowAxis<false>(passes, rays, coord, mask, n, m, k, zmin, zmax, out);
}
SL_SIMD_DISPATCH(void, correctedPlaneRow,
                 (int passes, bool row, const float* rays, const float* coord, const uchar* mask, int n,
                  const ProjectorModel& m, const PlaneCoeffs& k, float zmin, float zmax, float* out),
                 (passes, row, rays, coord, mask, n, m, k, zmin, zmax, out))

// Both coordinates measured: each distorted pair (u, v) is undistorted to the ideal pair by
// three Newton steps of the Brown model on the normalised point (from the distorted point
// itself: quadratic convergence, well below 10⁻³ px even at k1 = −0.15), after which the two
// planes are intersected as without distortion (twoPlaneRow, epipolar test included).
SL_SIMD_INLINE void undistortPairRowBody(const float* __restrict up, const float* __restrict vp, int n,
                                         const ProjectorModel& m, float* __restrict ui, float* __restrict vi) {
    const float ifx = 1.f / m.fx, ify = 1.f / m.fy;
    for (int i = 0; i < n; ++i) {
        const float yd = (vp[i] - m.cy) * ify, xd = (up[i] - m.cx - m.s * yd) * ifx;
        float x = xd, y = yd;
#pragma GCC unroll 3
        for (int it = 0; it < 3; ++it) {
            const float r2 = x * x + y * y;
            const float rad = 1.f + r2 * (m.k1 + r2 * (m.k2 + r2 * m.k3));
            const float radp = m.k1 + r2 * (2.f * m.k2 + 3.f * m.k3 * r2);
            const float fx = x * rad + 2.f * m.p1 * x * y + m.p2 * (r2 + 2.f * x * x) - xd;
            const float fy = y * rad + m.p1 * (r2 + 2.f * y * y) + 2.f * m.p2 * x * y - yd;
            const float cross = 2.f * (x * y * radp + m.p1 * x + m.p2 * y);
            const float jxx = rad + 2.f * x * x * radp + 2.f * m.p1 * y + 6.f * m.p2 * x;
            const float jyy = rad + 2.f * y * y * radp + 6.f * m.p1 * y + 2.f * m.p2 * x;
            const float idet = 1.f / (jxx * jyy - cross * cross);
            x -= (jyy * fx - cross * fy) * idet;
            y -= (jxx * fy - cross * fx) * idet;
        }
        ui[i] = m.fx * x + m.s * y + m.cx;
        vi[i] = m.fy * y + m.cy;
    }
}
SL_SIMD_DISPATCH(void, undistortPairRow,
                 (const float* up, const float* vp, int n, const ProjectorModel& m, float* ui, float* vi),
                 (up, vp, n, m, ui, vi))

}  // namespace

// The rays at every kRayKnotStep-th column of each row (see raysFromKnots256), or an empty
// matrix when interpolating between them misses some exact ray by more than the tolerance.
cv::Mat rayKnots(const cv::Mat& rays, const CalibrationData& cal) {
    const int h = rays.rows, w = rays.cols, K = (w - 1) / kRayKnotStep + 2;
    cv::Mat pixels(h * K, 1, CV_64FC2);
    for (int y = 0; y < h; ++y)
        for (int j = 0; j < K; ++j) pixels.at<cv::Vec2d>(y * K + j) = cv::Vec2d(j * kRayKnotStep, y);
    cv::Mat undist, knots;
    cv::undistortPoints(pixels, undist, cv::Mat(cal.Kc), cv::Mat(cal.kc), cv::noArray(), cv::noArray(),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 40, 1e-12));
    undist.reshape(2, h).convertTo(knots, CV_32FC2);
    double worst = 0;
    for (int y = 0; y < h && worst <= kRayKnotTolerance; ++y) {
        const cv::Vec2f* r = rays.ptr<cv::Vec2f>(y);
        const cv::Vec2f* k = knots.ptr<cv::Vec2f>(y);
        for (int x = 0; x < w; ++x) {
            const int j = x / kRayKnotStep;
            const float t = static_cast<float>(x % kRayKnotStep) / kRayKnotStep;
            for (int c = 0; c < 2; ++c) {
                const float v = std::fma(t, k[j + 1][c] - k[j][c], k[j][c]);
                worst = std::max(worst, std::abs(double(v) - double(r[x][c])));
            }
        }
    }
    return worst <= kRayKnotTolerance ? knots : cv::Mat();
}

// correctedPlaneRow over the runs of 64-pixel chunks that hold a valid pixel; the others are
// written as NaN without the Newton steps. A scanned object in front of a dark background
// leaves most chunks empty.
void correctedRowRuns(int passes, bool row, const float* rays, const float* coord, const uchar* mask, int n,
                      const ProjectorModel& m, const PlaneCoeffs& k, float zmin, float zmax, float* out) {
    constexpr int kChunk = 64;
    auto anyValid = [&](int x0) {
        const int x1 = std::min(n, x0 + kChunk);
        uint64_t acc = 0;
        int x = x0;
        for (; x + 8 <= x1; x += 8) {
            uint64_t v;
            std::memcpy(&v, mask + x, 8);
            acc |= v;
        }
        for (; x < x1; ++x) acc |= mask[x];
        return acc != 0;
    };
    int x = 0;
    while (x < n) {
        const int start = x;
        const bool valid = anyValid(x);
        x = std::min(n, x + kChunk);  // the run's first chunk, tested above
        while (x < n && anyValid(x) == valid) x = std::min(n, x + kChunk);
        if (valid)
            correctedPlaneRow(passes, row, rays + 2 * start, coord + start, mask + start, x - start, m, k, zmin,
                              zmax, out + 3 * start);
        else
            std::fill(out + 3 * start, out + 3 * x, kNaN);
    }
}

struct Triangulator::Impl {
    CalibrationData cal;
    TriangulatorOptions opt;
    cv::Mat rays;  // CV_32FC2: undistorted normalised (x, y) of every raw camera pixel
    // CV_32FC2, h x K: the rays at x = j·kRayKnotStep (j < K, past the last column too); empty
    // where linear interpolation between them would miss a ray by more than kRayKnotTolerance.
    cv::Mat rayKnots;
    cv::Matx34d Pp;
    PlaneCoeffs planeU, planeV;
    bool projectorDistorted = false;

    struct KnotScratch {
        std::vector<float> dx, dy;  // rays of one row from the knots, or its undistorted pairs
    };
    ProjectorModel model;
};

Triangulator::Triangulator(const CalibrationData& calibration, const TriangulatorOptions& opt)
    : impl_(std::make_unique<Impl>()) {
    calibration.validate("triangulator calibration");
    Impl& m = *impl_;
    m.cal = calibration;
    m.opt = opt;
    const int w = calibration.frameWidth, h = calibration.frameHeight;

    // Rays of the raw (distorted) camera grid, computed once.
    cv::Mat pixels(h * w, 1, CV_64FC2);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) pixels.at<cv::Vec2d>(y * w + x) = cv::Vec2d(x, y);
    cv::Mat undist;
    cv::undistortPoints(pixels, undist, cv::Mat(calibration.Kc), cv::Mat(calibration.kc),
                        cv::noArray(), cv::noArray(),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 40,
                                         1e-12));
    undist.reshape(2, h).convertTo(m.rays, CV_32FC2);
    m.rayKnots = rayKnots(m.rays, calibration);

    cv::Matx34d Rt;
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) Rt(r, c) = calibration.Rp(r, c);
        Rt(r, 3) = calibration.Tp[r];
    }
    m.Pp = calibration.Kp * Rt;
    m.planeU = planeCoeffs(m.Pp, 0);
    m.planeV = planeCoeffs(m.Pp, 1);
    for (int i = 0; i < 5; ++i) m.projectorDistorted |= calibration.kp[i] != 0.0;
    ProjectorModel& pm = m.model;
    for (int i = 0; i < 9; ++i) pm.r[i] = static_cast<float>(calibration.Rp.val[i]);
    for (int i = 0; i < 3; ++i) pm.t[i] = static_cast<float>(calibration.Tp[i]);
    pm.fx = static_cast<float>(calibration.Kp(0, 0));
    pm.fy = static_cast<float>(calibration.Kp(1, 1));
    pm.cx = static_cast<float>(calibration.Kp(0, 2));
    pm.cy = static_cast<float>(calibration.Kp(1, 2));
    pm.s = static_cast<float>(calibration.Kp(0, 1));
    pm.k1 = static_cast<float>(calibration.kp[0]);
    pm.k2 = static_cast<float>(calibration.kp[1]);
    pm.p1 = static_cast<float>(calibration.kp[2]);
    pm.p2 = static_cast<float>(calibration.kp[3]);
    pm.k3 = static_cast<float>(calibration.kp[4]);
}

Triangulator::~Triangulator() = default;
Triangulator::Triangulator(Triangulator&&) noexcept = default;
Triangulator& Triangulator::operator=(Triangulator&&) noexcept = default;

const CalibrationData& Triangulator::calibration() const { return impl_->cal; }

PointCloud Triangulator::triangulate(const DecodedMaps& maps) const {
    PointCloud out;
    triangulate(maps, out);
    return out;
}

void Triangulator::triangulate(const DecodedMaps& maps, PointCloud& out) const {
    const Impl& m = *impl_;
    const cv::Size size(m.cal.frameWidth, m.cal.frameHeight);
    const bool hasU = !maps.up.empty(), hasV = !maps.vp.empty();
    if (!hasU && !hasV) throw FrameError("triangulation needs up or vp; the decoder gave neither");
    auto checkMap = [&](const cv::Mat& mat, const char* name, int type) {
        if (mat.type() != type)
            throw FrameError(std::string("triangulation: ") + name + " has the wrong type");
        if (mat.size() != size)
            throw FrameError(std::string("triangulation: ") + name + " is " +
                             std::to_string(mat.cols) + "x" + std::to_string(mat.rows) +
                             " but the calibration is for " + std::to_string(size.width) + "x" +
                             std::to_string(size.height) + " camera frames");
    };
    if (hasU) checkMap(maps.up, "up", CV_32F);
    if (hasV) checkMap(maps.vp, "vp", CV_32F);
    checkMap(maps.mask, "mask", CV_8U);
    if (!maps.shading.empty()) checkMap(maps.shading, "shading", CV_8U);

    out.xyz.create(size, CV_32FC3);
    out.shading = maps.shading.empty() ? cv::Mat(size, CV_8U, cv::Scalar(255)) : maps.shading;
    const bool correct = m.opt.correctProjectorDistortion && m.projectorDistorted;
    cv::parallel_for_(cv::Range(0, size.height), [&](const cv::Range& r) {
        Impl::KnotScratch knotRays;
        const int passes = std::clamp(m.opt.projectorDistortionIterations, 1, 3);
        for (int y = r.start; y < r.end; ++y) {
            const float* rays = m.rays.ptr<float>(y);
            const uchar* mask = maps.mask.ptr<uchar>(y);
            float* o = out.xyz.ptr<float>(y);
            if (hasU && hasV) {
                const float *u = maps.up.ptr<float>(y), *v = maps.vp.ptr<float>(y);
                if (correct) {
                    knotRays.dx.resize(size.width);
                    knotRays.dy.resize(size.width);
                    undistortPairRow(u, v, size.width, m.model, knotRays.dx.data(), knotRays.dy.data());
                    u = knotRays.dx.data(), v = knotRays.dy.data();
                }
                twoPlaneRow(rays, u, v, mask, size.width, m.planeU, m.planeV, static_cast<float>(m.cal.Kp(0, 0)),
                            m.opt.maxEpipolarError, m.opt.minDepth, m.opt.maxDepth, o);
            }
            else if (hasU && !correct) {  // rows read back for the correction stay cached
                bool done = false;
                if (!m.rayKnots.empty()) {
                    const size_t padded = static_cast<size_t>(m.rayKnots.cols) * kRayKnotStep;
                    knotRays.dx.resize(padded);
                    knotRays.dy.resize(padded);
                    done = planeRowFromKnots(m.rayKnots.ptr<float>(y), maps.up.ptr<float>(y), mask, size.width,
                                             m.planeU, m.opt.minDepth, m.opt.maxDepth, o, knotRays.dx.data(),
                                             knotRays.dy.data());
                }
                if (!done)
                    planeRowStreaming(rays, maps.up.ptr<float>(y), mask, size.width, m.planeU, m.opt.minDepth,
                                      m.opt.maxDepth, o);
            }
            else if (correct)  // one coordinate, corrected
                correctedRowRuns(passes, !hasU, rays, hasU ? maps.up.ptr<float>(y) : maps.vp.ptr<float>(y), mask,
                                 size.width, m.model, hasU ? m.planeU : m.planeV, m.opt.minDepth, m.opt.maxDepth,
                                 o);
            else
                planeRow(rays, maps.vp.ptr<float>(y), mask, size.width, m.planeV, m.opt.minDepth,
                         m.opt.maxDepth, o);
        }
    });
}

}  // namespace sl
