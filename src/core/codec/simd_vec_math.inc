// Width-generic vector arithmetic shared by the hand-written row kernels (phase_group_simd.inc,
// the PhaseShiftDescatter decoder): GCC vector extensions on the lane types VF (float) and VI
// (int32), so that one source serves 8- and 16-lane builds. Included inside a namespace and a
// `#pragma GCC target` region, after the including file has defined kW (lanes per vector), VF
// and VI for that region's instruction set; kPi must be visible. No includes here: this file is
// spliced into an enclosing namespace, once per region.

#ifndef SL_VINLINE
#define SL_VINLINE __attribute__((always_inline)) inline
#endif

SL_VINLINE VF splat(float c) { return VF{} + c; }
SL_VINLINE VI splatI(int32_t c) { return VI{} + c; }
SL_VINLINE VF asF(VI v) { return (VF)v; }  // vector casts keep the bits
SL_VINLINE VI asI(VF v) { return (VI)v; }
SL_VINLINE VF toF(VI v) { return __builtin_convertvector(v, VF); }
SL_VINLINE VF vmin(VF a, VF b) { return a < b ? a : b; }
SL_VINLINE VF vmax(VF a, VF b) { return a > b ? a : b; }
SL_VINLINE VF loadF(const float* p) {
    VF v;
    __builtin_memcpy(&v, p, sizeof v);
    return v;
}
SL_VINLINE void storeF(float* p, VF v) { __builtin_memcpy(p, &v, sizeof v); }

// atan2(y, x) in [0, 2π) for U independent vectors, every statement issued for all of them in
// turn: the method of avx2::atan2p8n (π + atan2(−y, −x), octant arithmetic on sign bits, the
// polynomial of kernels::atan2p or, with kCoarse, of pstools::atan2pCoarse), whose comments
// give the derivation.
template <int U, bool kCoarse>
SL_VINLINE void atan2pn(const VF* y, const VF* x, VF* out) {
    const VI sgn = splatI(static_cast<int32_t>(0x80000000u));
    VF ax[U], ay[U], t[U], r0[U];
#pragma GCC unroll 4
    for (int j = 0; j < U; ++j) ax[j] = asF(asI(x[j]) & ~sgn), ay[j] = asF(asI(y[j]) & ~sgn);
#pragma GCC unroll 4
    for (int j = 0; j < U; ++j) t[j] = vmin(ax[j], ay[j]) / vmax(vmax(ax[j], ay[j]), splat(1e-30f));
    if (kCoarse) {
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) r0[j] = t[j] * (splat(0.78539816f + 0.2733f) - splat(0.2733f) * t[j]);
    } else {
        VF s[U], p[U];
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) s[j] = t[j] * t[j];
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) p[j] = splat(-0.0117212f) * s[j] + splat(0.05265332f);
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) p[j] = p[j] * s[j] + splat(-0.11643287f);
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) p[j] = p[j] * s[j] + splat(0.19354346f);
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) p[j] = p[j] * s[j] + splat(-0.33262347f);
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) p[j] = p[j] * s[j] + splat(0.99997726f);
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) r0[j] = p[j] * t[j];
    }
#pragma GCC unroll 4
    for (int j = 0; j < U; ++j) {
        const VI swap = ay[j] > ax[j], xpos = x[j] > splat(0.f);
        const VI sx = xpos & sgn, sy = ~asI(y[j]) & sgn;
        const VI flip = (swap & sgn) ^ sx ^ sy;
        VF off = asF((swap & asI(splat(1.57079632679f))) ^ sx);
        off = off + asF(xpos & asI(splat(kPi)));
        off = asF(asI(off) ^ sy) + splat(kPi);
        out[j] = vmin(asF(asI(r0[j]) ^ flip) + off, splat(6.28318501f));  // largest float below 2π
    }
}

