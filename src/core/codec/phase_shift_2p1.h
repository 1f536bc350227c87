// PhaseShift2p1 (spec §1.15): the "2+1" phase-shift method (Zhang & Yau, "High-speed
// three-dimensional shape measurement system using a modified two-plus-one phase-shifting
// algorithm", Opt. Eng. 46(11), 2007): two one-period sinusoids 90° apart, then a flat 128
// frame that gives the offset directly. Decoding is stateless: decode() uses one sequence.
// The original's inter-sequence motion compensation (global shift of the flat frame by phase
// correlation, ±1/3 of it applied to the two sinusoid frames) is available explicitly through
// decodeWithMotion(), which takes the previous sequence's flat frame; nothing is printed or
// written. The flat level 128 differs from the sinusoids' mean (trunc8 gives ~127.0): the
// decoder corrects this offset in proportion to the measured gain.
#pragma once

#include "core/codec/axis_codec.h"

namespace sl {

class PhaseShift2p1Encoder : public AxisEncoder {
public:
    using AxisEncoder::AxisEncoder;

protected:
    int axisPatternCount(const CodecAxis&) const override { return 3; }
    cv::Mat axisPattern(int k, const CodecAxis& a) const override;
};

class PhaseShift2p1Decoder : public AxisDecoder {
public:
    using AxisDecoder::AxisDecoder;

    // Motion-compensated decode: `previousFlat` is the flat frame of the previous sequence
    // (same size). Returns the maps and the estimated shift (camera px per sequence).
    DecodedMaps decodeWithMotion(const FrameSequence& frames, const cv::Mat& previousFlat,
                                 cv::Point2d* shift = nullptr) const;

protected:
    int axisPatternCount(const CodecAxis&) const override { return 3; }
    // shading = sat8(2·I3); mask: modulation B > 10, peak I3 + B < 254, no saturated sample
    // (the original's 80 < 2·I3 < 254 masked every pixel under ambient light).
    AxisMaps decodeAxis(const cv::Mat* frames, const CodecAxis& a) const override;
};

}  // namespace sl
