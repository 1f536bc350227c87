// A base for codecs whose patterns encode one projector axis at a time: the codec describes
// the patterns and the decoding for a single axis of length L (the column count W for the
// horizontal direction, the row count H for the vertical one), and this base takes care of
// the direction setting (spec §1.1: "both" = the horizontal block, then the vertical block),
// of tiling orientation (1 x W rows, H x 1 columns) and of merging the two axes' results.
#pragma once

#include <vector>

#include "core/codec/codec.h"

namespace sl {

// One projector axis as a codec sees it.
struct CodecAxis {
    bool vertical = false;  // false: columns (up), true: rows (vp)
    int length = 0;         // L: W or H
    int other = 0;          // the other screen dimension (for 2-D patterns)
};

// What decoding one axis yields.
struct AxisMaps {
    cv::Mat coord;    // CV_32F, projector px along the axis
    cv::Mat mask;     // CV_8U 0/255
    cv::Mat shading;  // CV_8U
};

std::vector<CodecAxis> codecAxes(const CodecParams& p);

class AxisEncoder : public Encoder {
public:
    using Encoder::Encoder;
    int numPatterns() const override;
    cv::Mat pattern(int k) const override;

protected:
    virtual int axisPatternCount(const CodecAxis& axis) const = 0;
    // Pattern k of one axis, laid out along the axis: 1 x L for 1-D patterns (or other x L for
    // 2-D ones, or 1 x 1 for flat ones). The base transposes it for the vertical axis.
    virtual cv::Mat axisPattern(int k, const CodecAxis& axis) const = 0;
};

class AxisDecoder : public Decoder {
public:
    using Decoder::Decoder;
    int numPatterns() const override;
    DecodedMaps decode(const FrameSequence& frames) const override;

protected:
    virtual int axisPatternCount(const CodecAxis& axis) const = 0;
    // `frames` points at this axis' axisPatternCount() camera frames (not transposed).
    virtual AxisMaps decodeAxis(const cv::Mat* frames, const CodecAxis& axis) const = 0;
};

}  // namespace sl
