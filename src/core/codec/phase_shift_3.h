// PhaseShift3 (spec §1.5): three full-screen sinusoids with one period across the screen,
// rounded to 8 bits. Decoded directly from the 3-step phase (no blur of up); pixels where the
// phase jumps (the single period wraps at the screen edge, or the depth is discontinuous) are
// masked by a central-difference test instead of the original's blur + Sobel, and so are
// pixels with a clipped (255) sample.
#pragma once

#include "core/codec/codec.h"

namespace sl {

class PhaseShift3Encoder : public Encoder {
public:
    explicit PhaseShift3Encoder(const CodecParams& p);
    int numPatterns() const override { return static_cast<int>(patterns_.size()); }
    cv::Mat pattern(int k) const override { return patterns_.at(k); }

private:
    std::vector<cv::Mat> patterns_;
};

class PhaseShift3Decoder : public Decoder {
public:
    explicit PhaseShift3Decoder(const CodecParams& p) : Decoder(p) {}
    int numPatterns() const override;
    DecodedMaps decode(const FrameSequence& frames) const override;
};

// Clears mask pixels whose 4-neighbours differ in `coord` by more than `maxJump` (phase
// wraps, depth discontinuities) and the one-pixel image border.
void maskCoordinateJumps(const cv::Mat& coord, float maxJump, cv::Mat& mask);

}  // namespace sl
