#include "core/codec/axis_codec.h"

#include "core/error.h"

namespace sl {

std::vector<CodecAxis> codecAxes(const CodecParams& p) {
    if (p.screenCols <= 0 || p.screenRows <= 0)
        throw CodecError("codec: the projector screen size must be positive, got " +
                         std::to_string(p.screenCols) + "x" + std::to_string(p.screenRows));
    std::vector<CodecAxis> axes;
    if (hasHorizontal(p.dir)) axes.push_back({false, p.screenCols, p.screenRows});
    if (hasVertical(p.dir)) axes.push_back({true, p.screenRows, p.screenCols});
    if (axes.empty()) throw CodecError("codec: direction 'none' encodes nothing");
    return axes;
}

int AxisEncoder::numPatterns() const {
    int n = 0;
    for (const auto& a : codecAxes(params_)) n += axisPatternCount(a);
    return n;
}

cv::Mat AxisEncoder::pattern(int k) const {
    if (k < 0) throw CodecError("pattern index " + std::to_string(k) + " out of range");
    for (const auto& a : codecAxes(params_)) {
        const int n = axisPatternCount(a);
        if (k < n) {
            cv::Mat p = axisPattern(k, a);
            if (!a.vertical) return p;
            cv::Mat t;
            cv::transpose(p, t);
            return t;
        }
        k -= n;
    }
    throw CodecError("pattern index out of range (the codec has " + std::to_string(numPatterns()) +
                     " patterns)");
}

int AxisDecoder::numPatterns() const {
    int n = 0;
    for (const auto& a : codecAxes(params_)) n += axisPatternCount(a);
    return n;
}

DecodedMaps AxisDecoder::decode(const FrameSequence& frames) const {
    checkFrames(frames);
    DecodedMaps out;
    int first = 0;
    for (const auto& a : codecAxes(params_)) {
        AxisMaps m = decodeAxis(frames.data() + first, a);
        first += axisPatternCount(a);
        (a.vertical ? out.vp : out.up) = m.coord;
        if (out.mask.empty()) {
            out.mask = m.mask;
            out.shading = m.shading;
        } else {
            cv::bitwise_and(out.mask, m.mask, out.mask);
        }
    }
    return out;
}

}  // namespace sl
