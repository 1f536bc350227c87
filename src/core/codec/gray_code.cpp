#include "core/codec/gray_code.h"
#include "core/util/simd_dispatch.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

#include <opencv2/core/utility.hpp>

#include "core/codec/phase_tools.h"

namespace sl {

int grayCodeBits(int n) {
    int bits = 0;
    while ((1 << bits) < n) ++bits;
    return bits;
}

namespace {
// Bit plane `bit` of gray(i) for i = 0..length-1, as a length x 1 column of 0/255.
cv::Mat grayPlane(int length, int bit) {
    cv::Mat v(length, 1, CV_8U);
    for (int i = 0; i < length; ++i)
        v.at<uchar>(i) = ((grayEncode(static_cast<unsigned>(i)) >> bit) & 1u) ? 255 : 0;
    return v;
}

int planesFor(int nbits, int wanted) { return std::min(nbits, wanted); }

// One row: every bit plane against the per-pixel mid-level (bit = 2·plane > on + off), Gray to
// binary, then the stripe centre. 16 pixels per step in 16-bit lanes (kernels::I16x16), the code
// staying in a register across the planes; the tail takes the scalar form of the same arithmetic.
using kernels::appendBit;
using kernels::grayDecode16;
using kernels::I16x16;
using kernels::I16x8;
using kernels::I32x8;
using kernels::F32x8;
using kernels::load16;
SL_SIMD_INLINE void grayRowBody(const uchar* const* planes, int count, const uchar* __restrict on,
                                const uchar* __restrict off, int n, int missing, int extent,
                                float* __restrict coord) {
    const float stripe = static_cast<float>(1 << missing);
    const float centre = (stripe - 1.f) * 0.5f;
    const float maxCoord = static_cast<float>(extent - 1);
    int x = 0;
    for (; x + 16 <= n; x += 16) {
        I16x16 a, b, g = {};
        load16(on + x, a);
        load16(off + x, b);
        const I16x16 mid2 = a + b;
        for (int p = 0; p < count; ++p) {
            load16(planes[p] + x, a);
            appendBit(g, a << 1, mid2);  // 2·plane > on + off
        }
        grayDecode16(g);
        const I16x8 lo = __builtin_shufflevector(g, g, 0, 1, 2, 3, 4, 5, 6, 7);
        const I16x8 hi = __builtin_shufflevector(g, g, 8, 9, 10, 11, 12, 13, 14, 15);
        F32x8 c0 = __builtin_convertvector(__builtin_convertvector(lo, I32x8), F32x8) * stripe + centre;
        F32x8 c1 = __builtin_convertvector(__builtin_convertvector(hi, I32x8), F32x8) * stripe + centre;
        c0 = c0 < maxCoord ? c0 : maxCoord;
        c1 = c1 < maxCoord ? c1 : maxCoord;
        std::memcpy(coord + x, &c0, sizeof c0);
        std::memcpy(coord + x + 8, &c1, sizeof c1);
    }
    for (; x < n; ++x) {
        const int mid2 = on[x] + off[x];
        unsigned g = 0;
        for (int p = 0; p < count; ++p) g = (g << 1) | (2 * planes[p][x] > mid2 ? 1u : 0u);
        const float c = static_cast<float>(grayDecode(g)) * stripe + centre;
        coord[x] = c < maxCoord ? c : maxCoord;
    }
}
SL_SIMD_DISPATCH(void, grayRow,
                 (const uchar* const* planes, int count, const uchar* on, const uchar* off, int n, int missing,
                  int extent, float* coord),
                 (planes, count, on, off, n, missing, extent, coord))

void decodeGray(const FrameSequence& frames, int first, int planes, int nbits, int extent,
                cv::Mat& coord) {
    const cv::Size s = frames[0].size();
    coord.create(s, CV_32F);
    cv::parallel_for_(cv::Range(0, s.height), [&](const cv::Range& r) {
        std::vector<const uchar*> rows(planes);
        for (int y = r.start; y < r.end; ++y) {
            for (int p = 0; p < planes; ++p) rows[p] = frames[first + p].ptr<uchar>(y);
            grayRow(rows.data(), planes, frames[0].ptr<uchar>(y), frames[1].ptr<uchar>(y), s.width,
                    nbits - planes, extent, coord.ptr<float>(y));
        }
    });
}
}  // namespace

GrayCodeEncoder::GrayCodeEncoder(const CodecParams& p) : Encoder(p) {
    patterns_.push_back(cv::Mat(1, 1, CV_8U, cv::Scalar(255)));
    patterns_.push_back(cv::Mat(1, 1, CV_8U, cv::Scalar(0)));
    if (hasHorizontal(p.dir)) {
        const int nbits = grayCodeBits(p.screenCols);
        for (int i = 0; i < planesFor(nbits, kPlanesH); ++i)
            patterns_.push_back(grayPlane(p.screenCols, nbits - 1 - i).t());
    }
    if (hasVertical(p.dir)) {
        const int nbits = grayCodeBits(p.screenRows);
        for (int i = 0; i < planesFor(nbits, kPlanesV); ++i)
            patterns_.push_back(grayPlane(p.screenRows, nbits - 1 - i));
    }
    for (auto& m : patterns_) m = m.clone();
}

int GrayCodeDecoder::numPatterns() const {
    int n = 2;
    if (hasHorizontal(dir()))
        n += planesFor(grayCodeBits(params_.screenCols), GrayCodeEncoder::kPlanesH);
    if (hasVertical(dir()))
        n += planesFor(grayCodeBits(params_.screenRows), GrayCodeEncoder::kPlanesV);
    return n;
}

DecodedMaps GrayCodeDecoder::decode(const FrameSequence& frames) const {
    checkFrames(frames);
    DecodedMaps out;
    cv::subtract(frames[0], frames[1], out.shading);  // saturates at 0
    constexpr int kMinShading = 20;
    cv::compare(out.shading, kMinShading, out.mask, cv::CMP_GT);
    int first = 2;
    if (hasHorizontal(dir())) {
        const int nbits = grayCodeBits(params_.screenCols);
        const int planes = planesFor(nbits, GrayCodeEncoder::kPlanesH);
        decodeGray(frames, first, planes, nbits, params_.screenCols, out.up);
        first += planes;
    }
    if (hasVertical(dir())) {
        const int nbits = grayCodeBits(params_.screenRows);
        const int planes = planesFor(nbits, GrayCodeEncoder::kPlanesV);
        decodeGray(frames, first, planes, nbits, params_.screenRows, out.vp);
    }
    return out;
}

SL_REGISTER_CODEC("GrayCode", "Gray code, original pattern set (on, off, 10 column / 6 row planes)",
                  3, false, GrayCodeEncoder, GrayCodeDecoder);

}  // namespace sl
