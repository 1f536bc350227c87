// Width-generic body of PhaseShiftDescatter's hand-written single-axis row decoder
// (phase_shift_descatter.cpp): decodeRowKernelBody and finishAxisBody fused, reading the frames'
// bytes and the field of b's segments directly, so that nothing but the outputs leaves the
// registers. Included inside a namespace and a `#pragma GCC target` region, after
// simd_vec_math.inc and the including file's definitions, for that region's instruction set, of
//   VI loadU8(const uchar*)              kW bytes widened to int32
//   void storeMaskBytes(uchar*, VI)      kW bytes: 255 where the lane is set, else 0
//   void storeSatBytes(uchar*, VF)       kW bytes sat8(v) = trunc(min(v + ½, 255)), v ≥ 0
//   VF vsqrt(VF)                         lane-wise square root
//   void fieldAt(const float* seg, int x, VF& pc, VF& ps, VF& pd)
//                                        the field of b at pixels x … x + kW − 1 (x a multiple
//                                        of kW) from a row's segments (see expandFieldBody)
// and of kInvSqrt3, kInvTwoPi, kFieldBlock. The arithmetic is decodeRowKernelBody's, statement
// for statement (the atan2 is avx2::atan2p8n's form of the same polynomials).

// U·kW pixels from pixel x (chunk j at x + j·kW): the frames' bytes at src[k] + j·kW, the
// outputs at u, keep, conn, sh (+ j·kW). The chunks' statements are interleaved, so that the
// out-of-order core has independent work behind each chunk's long chain (two atan2, three
// roots, a division).
#define SL_EACH _Pragma("GCC unroll 4") for (int j = 0; j < U; ++j)
template <int U>
SL_VINLINE void descatterChunks(const uchar* const* src, int x, const float* seg, float cueScale, float p, float L,
                                float* u, uchar* keep, uchar* conn, uchar* sh) {
    const VF third = splat(1.f / 3), is3 = splat(kInvSqrt3), two = splat(2.f);
    const VI absMask = splatI(0x7fffffff);
    VF S[U], C[U], Sc[U], Cc[U], dm[U], pk[U], phase[U], cuePhase[U];
    SL_EACH {
        const int o = j * kW;
        const VI b0 = loadU8(src[0] + o), b1 = loadU8(src[1] + o), b2 = loadU8(src[2] + o);
        const VI b3 = loadU8(src[3] + o), b4 = loadU8(src[4] + o), b5 = loadU8(src[5] + o);
        const VF F0 = toF(b0), F1 = toF(b1), F2 = toF(b2), C0 = toF(b3), C1 = toF(b4), C2 = toF(b5);
        VI m = b0 > b1 ? b0 : b1;
        m = m > b2 ? m : b2;
        m = m > b3 ? m : b3;
        m = m > b4 ? m : b4;
        m = m > b5 ? m : b5;
        pk[j] = toF(m);
        S[j] = is3 * (F1 - F2), C[j] = (two * F0 - F1 - F2) * third;
        Sc[j] = is3 * (C1 - C2), Cc[j] = (two * C0 - C1 - C2) * third;
        dm[j] = ((F0 + F1 + F2) - (C0 + C1 + C2)) * third;
    }
    atan2pn<U, false>(S, C, phase);
    atan2pn<U, true>(Sc, Cc, cuePhase);  // the cue only picks the half period
    VF B2[U], B[U], xr[U], xc[U], A[U], sn[U], z[U];
    SL_EACH {
        B2[j] = S[j] * S[j] + C[j] * C[j];
        B[j] = vsqrt(B2[j]);
        xr[j] = two * dm[j] / vmax(vsqrt(Sc[j] * Sc[j] + Cc[j] * Cc[j]), splat(1e-20f));
        xc[j] = vmin(vmax(xr[j], splat(-1.f)), splat(1.f));
        z[j] = cuePhase[j] * splat(cueScale);
    }
    SL_EACH {
        // acosp
        const VF ax = asF(asI(xc[j]) & absMask);
        const VF poly = ((splat(-0.0187293f) * ax + splat(0.0742610f)) * ax - splat(0.2121144f)) * ax + splat(1.5707288f);
        const VF ra = vsqrt(splat(1.f) - ax) * poly;
        A[j] = (xc[j] < splat(0.f) ? splat(kPi) - ra : ra) * splat(kInvTwoPi);
        sn[j] = vsqrt(vmax(splat(0.f), splat(1.f) - xc[j] * xc[j]));
    }
    SL_EACH {
        VF pc, ps, pd;
        fieldAt(seg, x + j * kW, pc, ps, pd);
        const VF P = phase[j] * splat(-kInvTwoPi);
        const VF r = C[j] * pc - S[j] * ps, q = -S[j] * pc - C[j] * ps;
        const VF dp = xc[j] * r + sn[j] * q, dn = xc[j] * r - sn[j] * q;
        const VF best = vmax(dp, dn), R2 = pc * pc + ps * ps;
        const VF a = splat(0.5f) * (P + (dp >= dn ? A[j] : -A[j]));
        const VF h = a - z[j], h2 = two * h;
        const VF magic = splat(12582912.f);
        const VF dz = h - splat(0.5f) * ((h2 + magic) - magic);
        const VF coord = (z[j] + dz) * splat(p);
        storeF(u + j * kW, coord);
        const VF own = vmin(vmin(splat(3.f) * B[j] - splat(25.f), splat(255.f) - pk[j]),
                            splat(1.2f) - asF(asI(xr[j]) & absMask));
        const VF m0 = vmin(vmin(own, R2 - splat(0.25f) * pd * pd), vmin(coord + splat(0.5f), splat(L - 0.5f) - coord));
        const VF g1 = vmin(splat(0.91f) - xc[j] * xc[j], vmin(best, best * best - splat(0.65451f) * B2[j] * R2));
        const VF g2 = vmin(splat(0.15f) - asF(asI(dz) & absMask), vmin(coord - splat(1.5f), splat(L - 2.5f) - coord));
        const VF g = vmin(m0, vmin(g1, g2));
        storeMaskBytes(keep + j * kW, g > splat(0.f));
        storeMaskBytes(conn + j * kW, m0 > splat(0.f));
        storeSatBytes(sh + j * kW, splat(3.f) * B[j]);
    }
}
#undef SL_EACH

// The row: whole vectors in place, the last partial one through zero-padded copies.
SL_VINLINE void descatterRowV(const uchar* const* I, const float* seg, int n, float cueScale, float p,
                              float L, float* u, uchar* keep, uchar* conn, uchar* sh) {
    constexpr int U = kDescatterInterleave;
    int x = 0;
    for (; x + U * kW <= n; x += U * kW) {
        if ((x & 63) < U * kW)
            for (int k = 0; k < 6; ++k) __builtin_prefetch(I[k] + x + 4096);
        const uchar* src[6];
        for (int k = 0; k < 6; ++k) src[k] = I[k] + x;
        descatterChunks<U>(src, x, seg, cueScale, p, L, u + x, keep + x, conn + x, sh + x);
    }
    for (; x + kW <= n; x += kW) {
        const uchar* src[6];
        for (int k = 0; k < 6; ++k) src[k] = I[k] + x;
        descatterChunks<1>(src, x, seg, cueScale, p, L, u + x, keep + x, conn + x, sh + x);
    }
    if (x < n) {
        const int m = n - x;
        uchar in[6][kW] = {}, ok[kW], cn[kW], s[kW];
        float c[kW];
        const uchar* src[6];
        for (int k = 0; k < 6; ++k) {
            std::copy(I[k] + x, I[k] + n, in[k]);
            src[k] = in[k];
        }
        descatterChunks<1>(src, x, seg, cueScale, p, L, c, ok, cn, s);
        std::copy(c, c + m, u + x);
        std::copy(ok, ok + m, keep + x);
        std::copy(cn, cn + m, conn + x);
        std::copy(s, s + m, sh + x);
    }
}

// cueSampleBody from the frames' bytes (blockBody and cueSampleBody fused): kW pixels from src.
SL_VINLINE void descatterSampleChunk(const uchar* const* src, float cueScale, float* sgn, float* pr, float* pi,
                                     float* mr, float* mi) {
    const VI b0 = loadU8(src[0]), b1 = loadU8(src[1]), b2 = loadU8(src[2]);
    const VI b3 = loadU8(src[3]), b4 = loadU8(src[4]), b5 = loadU8(src[5]);
    const VF F0 = toF(b0), F1 = toF(b1), F2 = toF(b2), C0 = toF(b3), C1 = toF(b4), C2 = toF(b5);
    VI pkI = b0 > b1 ? b0 : b1;
    pkI = pkI > b2 ? pkI : b2;
    pkI = pkI > b3 ? pkI : b3;
    pkI = pkI > b4 ? pkI : b4;
    pkI = pkI > b5 ? pkI : b5;
    const VF pk = toF(pkI);
    const VF third = splat(1.f / 3), is3 = splat(kInvSqrt3);
    VF y[2], xx[2], ph[2];
    y[0] = is3 * (F1 - F2), xx[0] = (splat(2.f) * F0 - F1 - F2) * third;  // S, C
    y[1] = is3 * (C1 - C2), xx[1] = (splat(2.f) * C0 - C1 - C2) * third;  // Sc, Cc
    atan2pn<2, false>(y, xx, ph);
    const VF S = y[0], C = xx[0], Sc = y[1], Cc = xx[1];
    const VF P = ph[0] * splat(-kInvTwoPi), z = ph[1] * splat(cueScale);
    const VF B = vsqrt(S * S + C * C), Bc = vsqrt(Sc * Sc + Cc * Cc);
    const VF dm = ((F0 + F1 + F2) - (C0 + C1 + C2)) * third;
    const VF xr = splat(2.f) * dm / vmax(Bc, splat(1e-20f));
    const VF xc = vmin(vmax(xr, splat(-1.f)), splat(1.f));
    const VI absMask = splatI(0x7fffffff);
    const VF ax = asF(asI(xc) & absMask);
    const VF poly = ((splat(-0.0187293f) * ax + splat(0.0742610f)) * ax - splat(0.2121144f)) * ax + splat(1.5707288f);
    const VF ra = vsqrt(splat(1.f) - ax) * poly;
    const VF A = (xc < splat(0.f) ? splat(kPi) - ra : ra) * splat(kInvTwoPi);
    const VF magic = splat(12582912.f);
    const VF hm = splat(0.5f) * (P - A) - z, hp = splat(0.5f) * (P + A) - z;
    const VF hm2 = splat(2.f) * hm, hp2 = splat(2.f) * hp;
    const VF am = asF(asI(hm - splat(0.5f) * ((hm2 + magic) - magic)) & absMask);
    const VF ap = asF(asI(hp - splat(0.5f) * ((hp2 + magic) - magic)) & absMask);
    const VF own = vmin(vmin(splat(3.f) * B - splat(25.f), splat(255.f) - pk),
                        splat(1.2f) - asF(asI(xr) & absMask));
    const VF clear = vmin(vmin(own, splat(0.9775f) - xc * xc),
                          vmin(splat(0.6f * kInvTwoPi) - vmin(am, ap), asF(asI(am - ap) & absMask) - splat(0.12f)));
    storeF(sgn, clear > splat(0.f) ? (ap < am ? splat(1.f) : splat(-1.f)) : splat(0.f));
    const VF inv = splat(1.f) / vmax(B, splat(1e-20f));
    const VF cu = C * inv, su = -S * inv, sn = vsqrt(vmax(splat(0.f), splat(1.f) - xc * xc));
    const VI keep = own > splat(0.f);
    storeF(pr, asF(asI(cu * xc + su * sn) & keep));
    storeF(pi, asF(asI(su * xc - cu * sn) & keep));
    storeF(mr, asF(asI(cu * xc - su * sn) & keep));
    storeF(mi, asF(asI(su * xc + cu * sn) & keep));
}

// A sampled row: whole vectors in place, the last partial one through zero-padded copies.
SL_VINLINE void descatterSampleRowV(const uchar* const* I, int n, float cueScale, float* sgn, float* pr, float* pi,
                                    float* mr, float* mi) {
    int x = 0;
    for (; x + kW <= n; x += kW) {
        const uchar* src[6];
        for (int k = 0; k < 6; ++k) src[k] = I[k] + x;
        descatterSampleChunk(src, cueScale, sgn + x, pr + x, pi + x, mr + x, mi + x);
    }
    if (x < n) {
        const int m = n - x;
        uchar in[6][kW] = {};
        float o[5][kW];
        const uchar* src[6];
        for (int k = 0; k < 6; ++k) {
            std::copy(I[k] + x, I[k] + n, in[k]);
            src[k] = in[k];
        }
        descatterSampleChunk(src, cueScale, o[0], o[1], o[2], o[3], o[4]);
        float* dst[5] = {sgn, pr, pi, mr, mi};
        for (int k = 0; k < 5; ++k) std::copy(o[k], o[k] + m, dst[k] + x);
    }
}
