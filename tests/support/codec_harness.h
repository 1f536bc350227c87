// An ideal camera for codec round trips: every camera pixel sees a known sub-pixel projector
// position (u, v); its grey value is the pattern sampled there with bilinear filtering, scaled
// by an albedo and offset by ambient light, then rounded to 8 bits. Pixels the projector does
// not reach (valid == 0) see only the ambient light.
#pragma once

#include <opencv2/core.hpp>

#include "core/codec/codec.h"

namespace sl::test {

struct IdealScene {
    cv::Mat u, v;    // CV_32F projector column / row seen by each camera pixel
    cv::Mat valid;   // CV_8U 255 where the projector reaches the pixel
};

// A slanted view of the whole screen: u and v vary affinely (with a slight shear) over the
// camera image and stay inside [margin, W-1-margin] x [margin, H-1-margin]. A rectangular
// region (the middle fifth in x, a band in y) is not lit by the projector.
IdealScene makeAffineScene(cv::Size camera, cv::Size screen, float margin = 2.f);

// Renders one camera frame per pattern of `encoder` for `scene`.
FrameSequence renderIdeal(const Encoder& encoder, const IdealScene& scene, float albedo = 1.f,
                          float ambient = 0.f);

// Statistics of |decoded - truth| over the pixels where both masks are set.
struct ErrorStats {
    double rms = 0, max = 0, p99 = 0;
    int count = 0;
};
ErrorStats coordinateError(const cv::Mat& decoded, const cv::Mat& truth, const cv::Mat& mask,
                           const cv::Mat& valid);

}  // namespace sl::test
