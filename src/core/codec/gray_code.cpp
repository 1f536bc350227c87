#include "core/codec/gray_code.h"
#include "core/util/simd_dispatch.h"

#include <algorithm>
#include <cstdint>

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

// Adds one bit plane to the per-pixel code: bit = pixel brighter than the mid-level.
SL_SIMD_INLINE void accumulatePlaneBody(const uchar* __restrict plane, const uchar* __restrict on,
                     const uchar* __restrict off, int n, uint16_t* __restrict code) {
    for (int x = 0; x < n; ++x) {
        const int mid2 = on[x] + off[x];
        code[x] = static_cast<uint16_t>((code[x] << 1) | (2 * plane[x] > mid2 ? 1 : 0));
    }
}
SL_SIMD_DISPATCH(void, accumulatePlane, (const uchar* plane, const uchar* on, const uchar* off, int n, uint16_t* code), (plane, on, off, n, code))

// Gray -> binary over the projected (most significant) bits, then the stripe centre.
SL_SIMD_INLINE void codeToCoordinateBody(const uint16_t* __restrict code, int n, int missing, int extent,
                      float* __restrict coord) {
    const float stripe = static_cast<float>(1 << missing);
    const float centre = (stripe - 1.f) * 0.5f;
    const float maxCoord = static_cast<float>(extent - 1);
    for (int x = 0; x < n; ++x) {
        unsigned g = code[x];
        g ^= g >> 1;
        g ^= g >> 2;
        g ^= g >> 4;
        g ^= g >> 8;
        const float c = static_cast<float>(static_cast<int>(g)) * stripe + centre;
        coord[x] = c < maxCoord ? c : maxCoord;
    }
}
SL_SIMD_DISPATCH(void, codeToCoordinate, (const uint16_t* code, int n, int missing, int extent, float* coord), (code, n, missing, extent, coord))

void decodeGray(const FrameSequence& frames, int first, int planes, int nbits, int extent,
                cv::Mat& coord) {
    const cv::Size s = frames[0].size();
    coord.create(s, CV_32F);
    cv::parallel_for_(cv::Range(0, s.height), [&](const cv::Range& r) {
        std::vector<uint16_t> code(s.width);
        for (int y = r.start; y < r.end; ++y) {
            std::fill(code.begin(), code.end(), 0);
            for (int p = 0; p < planes; ++p)
                accumulatePlane(frames[first + p].ptr<uchar>(y), frames[0].ptr<uchar>(y),
                                frames[1].ptr<uchar>(y), s.width, code.data());
            codeToCoordinate(code.data(), s.width, nbits - planes, extent, coord.ptr<float>(y));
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
