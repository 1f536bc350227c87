// PhaseShift2x3 (spec §1.9), the recommended codec: per direction a 3-step phase shift with
// 16 periods plus a 3-step single-period cue, unwrapped temporally with a consistency test.
// A pixel with a clipped (255) sample in any of the six frames is masked: the clipped sample
// bends its phase (the original decoded it).
// The internal Calibration codec (spec §1.17) is the same pattern set in both directions with
// a lower modulation threshold.
#pragma once

#include "core/codec/codec.h"

namespace sl {

class PhaseShift2x3Encoder : public Encoder {
public:
    explicit PhaseShift2x3Encoder(const CodecParams& p);
    int numPatterns() const override { return static_cast<int>(patterns_.size()); }
    cv::Mat pattern(int k) const override { return patterns_.at(k); }

    static constexpr int kPeriods = 16;

private:
    std::vector<cv::Mat> patterns_;
};

class PhaseShift2x3Decoder : public Decoder {
public:
    // minShading: mask threshold on 3B (magnitude3 of the first three frames).
    explicit PhaseShift2x3Decoder(const CodecParams& p, float minShading = 55.f);
    int numPatterns() const override;
    DecodedMaps decode(const FrameSequence& frames) const override;

private:
    float minShading_;
};

class CalibrationDecoder : public PhaseShift2x3Decoder {
public:
    explicit CalibrationDecoder(const CodecParams& p) : PhaseShift2x3Decoder(p, 10.f) {}
};

}  // namespace sl
