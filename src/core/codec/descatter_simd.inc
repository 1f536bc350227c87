// Width-generic body of PhaseShiftDescatter's hand-written single-axis row decoder
// (phase_shift_descatter.cpp): decodeRowKernelBody and finishAxisBody fused, reading the frames'
// bytes and the field of b's segments directly, with nothing in memory between them but a
// strip of block quantities in L1. Included inside a namespace and a `#pragma GCC target` region, after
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

// One chunk of a 6-frame block from the frames' bytes at src[k] + d: the fine and cue frames'
// 3-step sums (B·e^{iφ} = C + iS), their mean difference and the largest sample.
struct BlockChunk {
    VF S, C, Sc, Cc, dm, pk;
};
SL_VINLINE BlockChunk loadBlockChunk(const uchar* const* src, int d) {
    const VI b0 = loadU8(src[0] + d), b1 = loadU8(src[1] + d), b2 = loadU8(src[2] + d);
    const VI b3 = loadU8(src[3] + d), b4 = loadU8(src[4] + d), b5 = loadU8(src[5] + d);
    const VF F0 = toF(b0), F1 = toF(b1), F2 = toF(b2), C0 = toF(b3), C1 = toF(b4), C2 = toF(b5);
    VI m = b0 > b1 ? b0 : b1;
    m = m > b2 ? m : b2;
    m = m > b3 ? m : b3;
    m = m > b4 ? m : b4;
    m = m > b5 ? m : b5;
    const VF third = splat(1.f / 3), is3 = splat(kInvSqrt3), two = splat(2.f);
    return {is3 * (F1 - F2),          (two * F0 - F1 - F2) * third,
            is3 * (C1 - C2),          (two * C0 - C1 - C2) * third,
            ((F0 + F1 + F2) - (C0 + C1 + C2)) * third, toF(m)};
}

// The row is decoded in strips of kStrip pixels, each in two passes over its chunks of kW
// pixels, with the block quantities in between in a small buffer (it stays in L1): one pass
// with every quantity live spills most of them on the 16 registers of the AVX2 build.
constexpr int kStrip = 128;
struct DescatterStrip {
    float P[kStrip], z[kStrip], S[kStrip], C[kStrip], B2[kStrip], xr[kStrip], own[kStrip];
};

#define SL_EACH _Pragma("GCC unroll 4") for (int j = 0; j < U; ++j)
// First pass, U·kW pixels from the frames' bytes at src[k] (chunk j at src[k] + j·kW) into the
// strip at offset o: P = −φ/2π, the cue z in periods, S, C, B², cos(a − b) unclamped (xr), the
// pixel's own tests as a margin (3B > 25, no clipped sample, |xr| < 1.2); and the shading.
template <int U>
SL_VINLINE void descatterBlockChunks(const uchar* const* src, int o, float cueScale, DescatterStrip& t, uchar* sh) {
    const VF two = splat(2.f);
    const VI absMask = splatI(0x7fffffff);
    VF S[U], C[U], Sc[U], Cc[U], dm[U], pk[U], phase[U], cuePhase[U];
    SL_EACH {
        const BlockChunk c = loadBlockChunk(src, j * kW);
        S[j] = c.S, C[j] = c.C, Sc[j] = c.Sc, Cc[j] = c.Cc, dm[j] = c.dm, pk[j] = c.pk;
    }
    atan2pn<U, false>(S, C, phase);
    atan2pn<U, true>(Sc, Cc, cuePhase);  // the cue only picks the half period
    SL_EACH {
        const int i = o + j * kW;
        const VF B2 = S[j] * S[j] + C[j] * C[j], B = vsqrt(B2);
        const VF xr = two * dm[j] / vmax(vsqrt(Sc[j] * Sc[j] + Cc[j] * Cc[j]), splat(1e-20f));
        storeF(t.P + i, phase[j] * splat(-kInvTwoPi));
        storeF(t.z + i, cuePhase[j] * splat(cueScale));
        storeF(t.S + i, S[j]);
        storeF(t.C + i, C[j]);
        storeF(t.B2 + i, B2);
        storeF(t.xr + i, xr);
        storeF(t.own + i, vmin(vmin(splat(3.f) * B - splat(25.f), splat(255.f) - pk[j]),
                               splat(1.2f) - asF(asI(xr) & absMask)));
        storeSatBytes(sh + j * kW, splat(3.f) * B);
    }
}

// Second pass, U·kW pixels of the strip from offset o (pixel x of the row): the field of b, the
// sign, the half period and the margins; the coordinate at u, the masks at keep and conn.
template <int U>
SL_VINLINE void descatterChooseChunks(const DescatterStrip& t, int o, int x, const float* seg, float p, float L,
                                      float* u, uchar* keep, uchar* conn) {
    const VI absMask = splatI(0x7fffffff);
    SL_EACH {
        const int i = o + j * kW;
        VF pc, ps, pd;
        fieldAt(seg, x + j * kW, pc, ps, pd);
        const VF S = loadF(t.S + i), C = loadF(t.C + i), xr = loadF(t.xr + i), z = loadF(t.z + i);
        const VF xc = vmin(vmax(xr, splat(-1.f)), splat(1.f));
        // acosp
        const VF ax = asF(asI(xc) & absMask);
        const VF poly = ((splat(-0.0187293f) * ax + splat(0.0742610f)) * ax - splat(0.2121144f)) * ax + splat(1.5707288f);
        const VF ra = vsqrt(splat(1.f) - ax) * poly;
        const VF A = (xc < splat(0.f) ? splat(kPi) - ra : ra) * splat(kInvTwoPi);
        const VF sn = vsqrt(vmax(splat(0.f), splat(1.f) - xc * xc));
        const VF r = C * pc - S * ps, q = -S * pc - C * ps;
        const VF dp = xc * r + sn * q, dn = xc * r - sn * q;
        const VF best = vmax(dp, dn), R2 = pc * pc + ps * ps;
        const VF a = splat(0.5f) * (loadF(t.P + i) + (dp >= dn ? A : -A));
        const VF h = a - z, h2 = splat(2.f) * h;
        const VF magic = splat(12582912.f);
        const VF dz = h - splat(0.5f) * ((h2 + magic) - magic);
        const VF coord = (z + dz) * splat(p);
        storeF(u + j * kW, coord);
        const VF m0 = vmin(vmin(loadF(t.own + i), R2 - splat(0.25f) * pd * pd),
                           vmin(coord + splat(0.5f), splat(L - 0.5f) - coord));
        const VF g1 = vmin(splat(0.91f) - xc * xc, vmin(best, best * best - splat(0.65451f) * loadF(t.B2 + i) * R2));
        const VF g2 = vmin(splat(0.15f) - asF(asI(dz) & absMask), vmin(coord - splat(1.5f), splat(L - 2.5f) - coord));
        const VF g = vmin(m0, vmin(g1, g2));
        storeMaskBytes(keep + j * kW, g > splat(0.f));
        storeMaskBytes(conn + j * kW, m0 > splat(0.f));
    }
}
#undef SL_EACH

// m whole chunks' worth of pixels (m ≤ kStrip, a multiple of kW) from pixel x, both passes.
SL_VINLINE void descatterStrip(const uchar* const* I, int x, int m, const float* seg, float cueScale, float p,
                               float L, DescatterStrip& t, float* u, uchar* keep, uchar* conn, uchar* sh) {
    constexpr int U = kDescatterInterleave;
    int o = 0;
    for (; o < m; o += (o + U * kW <= m ? U * kW : kW)) {
        if (((x + o) & 63) < U * kW)
            for (int k = 0; k < 6; ++k) __builtin_prefetch(I[k] + x + o + 4096);
        const uchar* src[6];
        for (int k = 0; k < 6; ++k) src[k] = I[k] + x + o;
        if (o + U * kW <= m)
            descatterBlockChunks<U>(src, o, cueScale, t, sh + x + o);
        else
            descatterBlockChunks<1>(src, o, cueScale, t, sh + x + o);
    }
    for (o = 0; o < m; o += (o + U * kW <= m ? U * kW : kW)) {
        if (o + U * kW <= m)
            descatterChooseChunks<U>(t, o, x + o, seg, p, L, u + x + o, keep + x + o, conn + x + o);
        else
            descatterChooseChunks<1>(t, o, x + o, seg, p, L, u + x + o, keep + x + o, conn + x + o);
    }
}

// The row: whole strips, then the whole chunks left, then the last partial chunk through
// zero-padded copies.
SL_VINLINE void descatterRowV(const uchar* const* I, const float* seg, int n, float cueScale, float p,
                              float L, float* u, uchar* keep, uchar* conn, uchar* sh) {
    DescatterStrip t;
    int x = 0;
    while (x + kW <= n) {
        const int m = std::min(kStrip, (n - x) / kW * kW);
        descatterStrip(I, x, m, seg, cueScale, p, L, t, u, keep, conn, sh);
        x += m;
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
        descatterBlockChunks<1>(src, 0, cueScale, t, s);
        descatterChooseChunks<1>(t, 0, x, seg, p, L, c, ok, cn);
        std::copy(c, c + m, u + x);
        std::copy(ok, ok + m, keep + x);
        std::copy(cn, cn + m, conn + x);
        std::copy(s, s + m, sh + x);
    }
}

// cueSampleBody from the frames' bytes (blockBody and cueSampleBody fused): kW pixels from src.
SL_VINLINE void descatterSampleChunk(const uchar* const* src, float cueScale, float* sgn, float* pr, float* pi,
                                     float* mr, float* mi) {
    const BlockChunk c = loadBlockChunk(src, 0);
    const VF pk = c.pk;
    VF y[2] = {c.S, c.Sc}, xx[2] = {c.C, c.Cc}, ph[2];
    atan2pn<2, false>(y, xx, ph);
    const VF S = y[0], C = xx[0], Sc = y[1], Cc = xx[1];
    const VF P = ph[0] * splat(-kInvTwoPi), z = ph[1] * splat(cueScale);
    const VF B = vsqrt(S * S + C * C), Bc = vsqrt(Sc * Sc + Cc * Cc);
    const VF xr = splat(2.f) * c.dm / vmax(Bc, splat(1e-20f));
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

// Both directions (solveBody and finishBody over blockBody's quantities), in strips as the single
// axis: per block the fine phase f = −φ/2π, the cue coordinate, B and the peak; then the solve.
struct DescatterBothStrip {
    float f[2][kStrip], cue[2][kStrip], B[2][kStrip], pk[2][kStrip];
};

#define SL_EACH _Pragma("GCC unroll 4") for (int j = 0; j < U; ++j)
// First pass for block b of U·kW pixels from the frames' bytes at src[k], into the strip at o.
template <int U>
SL_VINLINE void descatterBothBlockChunks(const uchar* const* src, int o, int b, float cueScale,
                                         DescatterBothStrip& t) {
    VF S[U], C[U], Sc[U], Cc[U], phase[U], cuePhase[U];
    SL_EACH {
        const BlockChunk c = loadBlockChunk(src, j * kW);
        storeF(t.pk[b] + o + j * kW, c.pk);
        S[j] = c.S, C[j] = c.C, Sc[j] = c.Sc, Cc[j] = c.Cc;
    }
    atan2pn<U, false>(S, C, phase);
    atan2pn<U, false>(Sc, Cc, cuePhase);
    SL_EACH {
        const int i = o + j * kW;
        storeF(t.f[b] + i, phase[j] * splat(-kInvTwoPi));
        storeF(t.cue[b] + i, cuePhase[j] * splat(cueScale));
        storeF(t.B[b] + i, vsqrt(S[j] * S[j] + C[j] * C[j]));
    }
}

// Second pass: the periods from the cues, the exact 2x2 solve, the margins; up, vp, mask and
// shading of U·kW pixels from strip offset o.
template <int U>
SL_VINLINE void descatterSolveChunks(const DescatterBothStrip& t, int o, const BothConsts& k, float* up, float* vp,
                                     uchar* mask, uchar* sh) {
    const VI absMask = splatI(0x7fffffff);
    const VF magic = splat(12582912.f);
    SL_EACH {
        const int i = o + j * kW;
        const VF fh = loadF(t.f[0] + i), fv = loadF(t.f[1] + i), c0 = loadF(t.cue[0] + i), r0 = loadF(t.cue[1] + i);
        const VF Bh = loadF(t.B[0] + i), Bv = loadF(t.B[1] + i);
        const VF eh = c0 * splat(k.a11) + r0 * splat(k.a12) - fh, ev = r0 * splat(k.a22) + c0 * splat(k.a21) - fv;
        const VF nh = fh + ((eh + magic) - magic), nv = fv + ((ev + magic) - magic);
        const VF c = splat(k.i11) * nh + splat(k.i12) * nv, r = splat(k.i21) * nh + splat(k.i22) * nv;
        storeF(up + j * kW, c);
        storeF(vp + j * kW, r);
        const VF g1 = vmin(splat(3.f) * vmin(Bh, Bv) - splat(25.f),
                           splat(255.f) - vmax(loadF(t.pk[0] + i), loadF(t.pk[1] + i)));
        const VF g2 = vmin(splat(0.25f * k.ph) - asF(asI(c - c0) & absMask),
                           splat(0.25f * k.pv) - asF(asI(r - r0) & absMask));
        const VF g3 = vmin(vmin(c + splat(0.5f), splat(k.W) - c), vmin(r + splat(0.5f), splat(k.H) - r));
        storeMaskBytes(mask + j * kW, vmin(g1, vmin(g2, g3)) > splat(0.f));
        storeSatBytes(sh + j * kW, splat(3.f) * Bh);
    }
}
#undef SL_EACH

// Both directions on a row: Ih, Iv the two blocks' six frames; strips as descatterRowV.
SL_VINLINE void descatterBothRowV(const uchar* const* Ih, const uchar* const* Iv, int n, const BothConsts& k,
                                  float* up, float* vp, uchar* mask, uchar* sh) {
    constexpr int U = kDescatterInterleave;
    const float cueScale[2] = {k.W * kInvTwoPi, k.H * kInvTwoPi};
    const uchar* const* I[2] = {Ih, Iv};
    DescatterBothStrip t;
    auto strip = [&](const uchar* const* rows[2], int x, int m, float* u, float* v, uchar* ma, uchar* s) {
        for (int b = 0; b < 2; ++b)
            for (int o = 0; o < m; o += (o + U * kW <= m ? U * kW : kW)) {
                if (((x + o) & 63) < U * kW)
                    for (int q = 0; q < 6; ++q) __builtin_prefetch(rows[b][q] + o + 4096);
                const uchar* src[6];
                for (int q = 0; q < 6; ++q) src[q] = rows[b][q] + o;
                if (o + U * kW <= m)
                    descatterBothBlockChunks<U>(src, o, b, cueScale[b], t);
                else
                    descatterBothBlockChunks<1>(src, o, b, cueScale[b], t);
            }
        for (int o = 0; o < m; o += (o + U * kW <= m ? U * kW : kW)) {
            if (o + U * kW <= m)
                descatterSolveChunks<U>(t, o, k, u + o, v + o, ma + o, s + o);
            else
                descatterSolveChunks<1>(t, o, k, u + o, v + o, ma + o, s + o);
        }
    };
    int x = 0;
    while (x + kW <= n) {
        const int m = std::min(kStrip, (n - x) / kW * kW);
        const uchar *h[6], *v[6];
        for (int q = 0; q < 6; ++q) h[q] = Ih[q] + x, v[q] = Iv[q] + x;
        const uchar* const* rows[2] = {h, v};
        strip(rows, x, m, up + x, vp + x, mask + x, sh + x);
        x += m;
    }
    if (x < n) {
        const int m = n - x;
        uchar in[2][6][kW] = {}, ma[kW], s[kW];
        float u[kW], v[kW];
        const uchar *h[6], *w[6];
        for (int b = 0; b < 2; ++b)
            for (int q = 0; q < 6; ++q) std::copy(I[b][q] + x, I[b][q] + n, in[b][q]);
        for (int q = 0; q < 6; ++q) h[q] = in[0][q], w[q] = in[1][q];
        const uchar* const* rows[2] = {h, w};
        strip(rows, x, kW, u, v, ma, s);
        std::copy(u, u + m, up + x);
        std::copy(v, v + m, vp + x);
        std::copy(ma, ma + m, mask + x);
        std::copy(s, s + m, sh + x);
    }
}

// GammaModel::linearise on a row (v: six rows of n samples), kW pixels at a time, statement for
// statement; the tables are read by explicit gathers (the compiler's builds of the scalar loop
// stay scalar). Needs of the including file: VF gatherF(const float* base, VI index).
SL_VINLINE VF lerpTableV(const float* lut, int bins, VF t) {
    t = vmin(vmax(t, splat(0.f)), splat(float(bins)));
    VI b = __builtin_convertvector(t, VI);  // t ≥ 0: truncation is the floor
    b = b < splatI(bins - 1) ? b : splatI(bins - 1);
    const VF w = t - toF(b), a = gatherF(lut, b);
    return a + w * (gatherF(lut + 1, b) - a);
}
SL_VINLINE VF floorV(VF x) {
    const VF t = toF(__builtin_convertvector(x, VI));
    return x < t ? t - splat(1.f) : t;
}
// Returns the first pixel left (the row's last partial vector) for the scalar code.
SL_VINLINE int lineariseRowV(float* v, int n, const float* phase, int phaseBins, const float* resp, int respBins,
                             const float* inv, int invBins) {
    int x = 0;
    for (; x + kW <= n; x += kW) {
        VF s[6];
        for (int k = 0; k < 6; ++k) s[k] = loadF(v + static_cast<size_t>(k) * n + x);
        const VF Sc = splat(kInvSqrt3) * (s[4] - s[5]), Cc = (splat(2.f) * s[3] - s[4] - s[5]) / splat(3.f);
        VF measured;
        atan2pn<1, false>(&Sc, &Cc, &measured);
        const VF theta = lerpTableV(phase, phaseBins, measured * splat(phaseBins * kInvTwoPi));
        const VF rs = splat(respBins * kInvTwoPi);
        VF m[3], mm = splat(0.f), mi = splat(0.f);
        for (int k = 0; k < 3; ++k) {
            VF t = theta - splat(kernels::kTwoPi * k / 3.0f);
            t = t - splat(kernels::kTwoPi) * floorV(t * splat(kInvTwoPi));
            m[k] = lerpTableV(resp, respBins, t * rs);
            mm = mm + m[k] / splat(3.f);
            mi = mi + s[3 + k] / splat(3.f);
        }
        VF sxx = splat(0.f), sxy = splat(0.f);
        for (int k = 0; k < 3; ++k) sxx = sxx + (m[k] - mm) * (m[k] - mm), sxy = sxy + (m[k] - mm) * (s[3 + k] - mi);
        const VF G = sxx > splat(1e-6f) ? sxy / vmax(sxx, splat(1e-6f)) : splat(0.f), A = mi - G * mm;
        const VI fit = G > splat(1.f);
        const VF Gs = fit ? G : splat(1.f), iG = splat(float(invBins)) / Gs;
        for (int k = 0; k < 6; ++k) {
            const VF w = A + Gs * lerpTableV(inv, invBins, (s[k] - A) * iG);
            storeF(v + static_cast<size_t>(k) * n + x, fit ? w : s[k]);
        }
    }
    return x;
}
