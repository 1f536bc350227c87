// Per-codec tolerances of the ideal-camera round trip (projector px on a 912 x 570 screen),
// shared by the round-trip and robustness tests. The 8-bit quantisation of the patterns
// limits one-period codecs: their phase error is about 0.0023/sqrt(N/2) rad, i.e. ~0.2 px on a
// 912 px axis, against ~0.015 px for a 16-period code.
#pragma once

#include <map>
#include <string>

namespace sl::test {

struct Tolerance {
    double rms;     // projector px
    double maxAbs;  // projector px
    double singleAxisCompleteness = 1.0;  // fraction of valid pixels required (1 = all)
};

// The codecs of this library other than the core's (which have their own tests).
inline const std::map<std::string, Tolerance>& tolerances() {
    static const std::map<std::string, Tolerance> t = {
        {"PhaseShift4", {0.35, 1.2}},          // one period, quantisation-limited
        {"PhaseShiftNStep", {0.05, 0.15}},
        {"FastRatio", {2.2, 6.0}},             // 8-bit ramp: one level = 3.6 px
        {"PhaseShift3FastWrap", {0.5, 1.5}},   // one period
        {"PhaseShift2p1", {0.6, 2.0}},         // one period, two samples
        {"PhaseShift3Unwrap", {0.12, 0.4, 0.99}},  // 4 periods; the outer pixel ring is dropped
        {"PhaseShiftModulated", {0.05, 0.2}},
        // Micro: near u = 0 and one pitch (75 px) from it every pitch is within a few % of a
        // whole number of periods, so neighbouring period candidates look alike; the decoder's
        // likelihood-margin test masks that band (0.08 % of the vertical view) instead of
        // guessing.
        {"PhaseShiftMicro", {0.05, 0.2, 0.995}},
        {"GrayCodeInverse", {0.15, 0.55}},    // sub-pixel edges; run ends keep the integer code
        {"GrayCodePhaseShift", {0.05, 0.15}},
        {"PhaseShiftHeterodyne", {0.05, 0.15}},
        {"PhaseShiftN", {0.05, 0.15}},
        {"PhaseShiftDescatter", {0.1, 0.5, 0.75}},  // single axis masks ambiguous pixels
    };
    return t;
}


// Largest period along an axis of the finest code, as a fraction of the axis length: an
// unwrapping error moves a pixel by at least this much.
inline double finestPeriodFraction(const std::string& name) {
    static const std::map<std::string, double> f = {
        {"PhaseShift4", 1.0}, {"FastRatio", 1.0}, {"PhaseShift3FastWrap", 1.0},
        {"PhaseShift2p1", 1.0}, {"PhaseShift3Unwrap", 0.25}, {"PhaseShiftNStep", 1.0 / 24},
        {"PhaseShiftModulated", 1.0 / 24}, {"PhaseShiftMicro", 70.0 / 912},
        {"PhaseShiftDescatter", 1.0 / 16}, {"GrayCodeInverse", 1.0 / 912},
        {"GrayCodePhaseShift", 1.0 / 32}, {"PhaseShiftHeterodyne", 1.0 / 70},
        {"PhaseShiftN", 1.0 / 32}};
    return f.at(name);
}

}  // namespace sl::test
