// PhaseShift3Unwrap (spec §1.7): a 3-step phase shift with 4 periods across the axis
// (phaseVector(L, 2πk/3, L/4)), unwrapped spatially by multilevel quality-guided flood fill
// (Zhang, Li & Yau, "Multilevel quality-guided phase unwrapping algorithm for real-time
// three-dimensional shape reconstruction", Appl. Opt. 46(1), 2007).
//
// Quality q = largest wrapped phase difference to a 4-neighbour. Levels are q <= mean, +1σ,
// +2σ, then the rest, each threshold at least a quarter, three eighths and half of the π/4 step
// limit (a pixel that far below the limit cannot be the site of an unwrapping decision, so a
// clean surface stays one level instead of noise-driven fragments); within a level pixels are
// unwrapped from already unwrapped neighbours by a scan-line fill over row spans, in
// alternating downward and upward sweeps (jump rule: the wrapped difference, i.e. a threshold
// of π, not the original's 0.5 rad). The fill starts in the largest connected region of
// best-level pixels, or at the reference (the original took the worst pixel; the region of the
// best-quality block can be a small object in front of a wall, whose narrow span also leaves
// its offset ambiguous). It never crosses a neighbour pair whose wrapped difference exceeds
// π/4 (a depth discontinuity or noise) and checks every neighbour index (the original read out
// of bounds).
//
// Further regions: a surface the fill cannot reach (cut off all round by steps above π/4, e.g.
// the table below a wall) is unwrapped by a fill of its own, largest first, and kept only when
// the screen alone fixes its offset: a single offset keeps (within 1 %) the most of its pixels
// inside [0, L), and keeps 98 % of them, i.e. it spans more than three of the four periods.
// Narrower separate surfaces are masked (tried only when 1 % of the frame and their best-level
// part already spans 2.9 periods).
//
// Projector gamma: an uncompensated response v^γ bends the 3-step phase by about
// −a(γ)·sin 3θ, which the spatially unwrapped phase keeps as a ripple of three cycles per
// fringe (7.5 px rms at γ = 2.2). The decoder takes the γ at which the correlation of the
// phase's second difference along rows with sin 3θ crosses zero (1 unless the linear
// projector's correlation is five standard errors from zero) and undoes the bend.
//
// Absolute offset: spatial unwrapping knows the coordinate only up to a whole period. Without
// a reference the decoder takes, of the period offsets that keep the most pixels of the first
// region (within 1 %) inside [0, L), the one whose mean coordinate is nearest the screen centre L/2.
// A view that spans more than three periods has one such offset; a narrower object fits at
// several, and the choice is then right when the object sits within L/8 of the middle of the
// projected image, as a rig is usually set up. Give a reference (a camera pixel and its known
// coordinate) with setReference() to make it exact (the fill then starts at the reference
// pixel, so every pixel connected to it is absolute). The original added a fixed 6π instead.
#pragma once

#include <optional>

#include "core/codec/axis_codec.h"

namespace sl {

class PhaseShift3UnwrapEncoder : public AxisEncoder {
public:
    using AxisEncoder::AxisEncoder;
    static constexpr int kPeriods = 4;

protected:
    int axisPatternCount(const CodecAxis&) const override { return 3; }
    cv::Mat axisPattern(int k, const CodecAxis& a) const override;
};

class PhaseShift3UnwrapDecoder : public AxisDecoder {
public:
    using AxisDecoder::AxisDecoder;

    // The projector coordinate (px, along `vertical` ? rows : columns) seen by camera pixel
    // `pixel`; fixes the period offset. The pixel must be valid after unwrapping.
    void setReference(cv::Point pixel, double coordinate, bool vertical = false);

protected:
    int axisPatternCount(const CodecAxis&) const override { return 3; }
    // shading = sat8(3B); mask 3B > 25, no saturated sample, reached by the unwrapper.
    AxisMaps decodeAxis(const cv::Mat* frames, const CodecAxis& a) const override;

private:
    struct Reference {
        cv::Point pixel;
        double coordinate;
    };
    std::optional<Reference> ref_[2];
};

}  // namespace sl
