#include "core/codec/phase_shift_2x3.h"

#include "core/codec/phase_tools.h"

namespace sl {

PhaseShift2x3Encoder::PhaseShift2x3Encoder(const CodecParams& p) : Encoder(p) {
    const int W = p.screenCols, H = p.screenRows;
    if (hasHorizontal(p.dir)) {
        for (int k = 0; k < 3; ++k)
            patterns_.push_back(pstools::phaseVector(W, pstools::kTwoPi * k / 3.f,
                                                     static_cast<float>(W) / kPeriods).t());
        for (int k = 0; k < 3; ++k)
            patterns_.push_back(
                pstools::phaseVector(W, pstools::kTwoPi * k / 3.f, static_cast<float>(W)).t());
    }
    if (hasVertical(p.dir)) {
        for (int k = 0; k < 3; ++k)
            patterns_.push_back(pstools::phaseVector(H, pstools::kTwoPi * k / 3.f,
                                                     static_cast<float>(H) / kPeriods));
        for (int k = 0; k < 3; ++k)
            patterns_.push_back(
                pstools::phaseVector(H, pstools::kTwoPi * k / 3.f, static_cast<float>(H)));
    }
    for (auto& m : patterns_) m = m.clone();  // make transposes continuous
}

PhaseShift2x3Decoder::PhaseShift2x3Decoder(const CodecParams& p, float minShading)
    : Decoder(p), minShading_(minShading) {}

int PhaseShift2x3Decoder::numPatterns() const {
    return 6 * ((hasHorizontal(dir()) ? 1 : 0) + (hasVertical(dir()) ? 1 : 0));
}

DecodedMaps PhaseShift2x3Decoder::decode(const FrameSequence& frames) const {
    checkFrames(frames);
    DecodedMaps out;
    pstools::PhaseCue3Params pp;
    pp.periods = PhaseShift2x3Encoder::kPeriods;
    pp.minShading = minShading_;
    int first = 0;
    if (hasHorizontal(dir())) {
        pp.extent = static_cast<float>(params_.screenCols);
        pstools::decodePhaseCue3(frames, 0, pp, out.up, out.mask, &out.shading);
        first = 6;
    }
    if (hasVertical(dir())) {
        pp.extent = static_cast<float>(params_.screenRows);
        cv::Mat maskV;
        // Shading always comes from the first three frames of the sequence (spec §1.9).
        pstools::decodePhaseCue3(frames, first, pp, out.vp, maskV,
                                 first == 0 ? &out.shading : nullptr);
        if (out.mask.empty())
            out.mask = maskV;
        else
            cv::bitwise_and(out.mask, maskV, out.mask);
    }
    return out;
}

SL_REGISTER_CODEC("PhaseShift2x3",
                  "3-step phase shift, 16 periods + 3-step single-period cue (recommended)", 3,
                  false, PhaseShift2x3Encoder, PhaseShift2x3Decoder);
SL_REGISTER_CODEC("Calibration",
                  "internal: PhaseShift2x3 patterns in both directions, low mask threshold", 3,
                  true, PhaseShift2x3Encoder, CalibrationDecoder);

}  // namespace sl
