// GrayCode (spec §1.14): all-on, all-off, then the 10 most significant bit planes of the
// column Gray code and the 6 most significant of the row Gray code, exactly as the original
// projects them. Decoding fixes the original's defects: each bit is decided against the
// mid-level (on + off) / 2 of that pixel, and the result is the centre of the decoded stripe
// (the unprojected low bits are unknown, so a column stripe is 2 px wide for W = 1824 and a row
// stripe 32 px for H = 1140), which makes the estimate unbiased.
#pragma once

#include "core/codec/codec.h"
#include "core/codec/phase_kernels.h"

namespace sl {

class GrayCodeEncoder : public Encoder {
public:
    explicit GrayCodeEncoder(const CodecParams& p);
    int numPatterns() const override { return static_cast<int>(patterns_.size()); }
    cv::Mat pattern(int k) const override { return patterns_.at(k); }

    static constexpr int kPlanesH = 10;
    static constexpr int kPlanesV = 6;

private:
    std::vector<cv::Mat> patterns_;
};

class GrayCodeDecoder : public Decoder {
public:
    explicit GrayCodeDecoder(const CodecParams& p) : Decoder(p) {}
    int numPatterns() const override;
    DecodedMaps decode(const FrameSequence& frames) const override;
};

// Number of bits needed to index `n` positions: ceil(log2 n).
int grayCodeBits(int n);
using kernels::grayDecode;
using kernels::grayEncode;

}  // namespace sl
