// PhaseShiftModulated (spec §1.12): nine 2-D patterns, the product of a column carrier
// Lx(c) = ½ + ½cos(2πc/(W/24) − 2πx/3) and a row carrier My(r) = ½ + ½cos(2πr/(H/16) − 2πy/3)
// at index 3x + y, then a 3-step single-period cue. For each x the 3-point DFT magnitude over y
// removes the row carrier (Dx ∝ Lx); the 3-step phase of D0..D2 is the column phase, unwrapped
// against the cue (true ratio 24, consistency test). The vertical direction uses the same nine
// frames with the roles of x and y exchanged (16 periods along rows) and a vertical cue;
// "both" is the nine frames, then the horizontal cue, then the vertical cue (15 frames).
// Writes no files (the original wrote the D images to the temp folder on every decode).
#pragma once

#include "core/codec/codec.h"

namespace sl {

class PhaseShiftModulatedEncoder : public Encoder {
public:
    explicit PhaseShiftModulatedEncoder(const CodecParams& p);
    int numPatterns() const override;
    cv::Mat pattern(int k) const override;
};

class PhaseShiftModulatedDecoder : public Decoder {
public:
    explicit PhaseShiftModulatedDecoder(const CodecParams& p);
    int numPatterns() const override;
    // shading = sat8(B) of the carrier-free sinusoid (first direction), mask shading > 20.
    DecodedMaps decode(const FrameSequence& frames) const override;
};

}  // namespace sl
