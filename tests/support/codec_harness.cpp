#include "support/codec_harness.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace sl::test {

IdealScene makeAffineScene(cv::Size camera, cv::Size screen, float margin) {
    IdealScene s;
    s.u.create(camera, CV_32F);
    s.v.create(camera, CV_32F);
    s.valid.create(camera, CV_8U);
    const float spanU = screen.width - 1 - 2 * margin, spanV = screen.height - 1 - 2 * margin;
    for (int y = 0; y < camera.height; ++y)
        for (int x = 0; x < camera.width; ++x) {
            const float fx = static_cast<float>(x) / (camera.width - 1);
            const float fy = static_cast<float>(y) / (camera.height - 1);
            // Slight shear so that rows and columns do not align with the projector grid.
            s.u.at<float>(y, x) = margin + spanU * (0.97f * fx + 0.03f * fy);
            s.v.at<float>(y, x) = margin + spanV * (0.96f * fy + 0.04f * (1 - fx));
            const bool shadow = fx > 0.4f && fx < 0.6f && fy > 0.3f && fy < 0.45f;
            s.valid.at<uchar>(y, x) = shadow ? 0 : 255;
        }
    return s;
}

namespace {
float bilinear(const cv::Mat& img, float x, float y) {
    x = std::clamp(x, 0.f, static_cast<float>(img.cols - 1));
    y = std::clamp(y, 0.f, static_cast<float>(img.rows - 1));
    const int x0 = std::min(static_cast<int>(x), img.cols - 2 < 0 ? 0 : img.cols - 2);
    const int y0 = std::min(static_cast<int>(y), img.rows - 2 < 0 ? 0 : img.rows - 2);
    const int x1 = std::min(x0 + 1, img.cols - 1), y1 = std::min(y0 + 1, img.rows - 1);
    const float ax = x - x0, ay = y - y0;
    const float a = img.at<uchar>(y0, x0), b = img.at<uchar>(y0, x1);
    const float c = img.at<uchar>(y1, x0), d = img.at<uchar>(y1, x1);
    return (1 - ay) * ((1 - ax) * a + ax * b) + ay * ((1 - ax) * c + ax * d);
}
}  // namespace

FrameSequence renderIdeal(const Encoder& encoder, const IdealScene& scene, float albedo,
                          float ambient) {
    FrameSequence frames;
    for (int k = 0; k < encoder.numPatterns(); ++k) {
        const cv::Mat pattern = encoder.fullPattern(k);
        cv::Mat f(scene.u.size(), CV_8U);
        for (int y = 0; y < f.rows; ++y)
            for (int x = 0; x < f.cols; ++x) {
                float value = ambient;
                if (scene.valid.at<uchar>(y, x))
                    value += albedo * bilinear(pattern, scene.u.at<float>(y, x),
                                               scene.v.at<float>(y, x));
                f.at<uchar>(y, x) = cv::saturate_cast<uchar>(value);
            }
        frames.push_back(f);
    }
    return frames;
}

ErrorStats coordinateError(const cv::Mat& decoded, const cv::Mat& truth, const cv::Mat& mask,
                           const cv::Mat& valid) {
    std::vector<double> errs;
    for (int y = 0; y < truth.rows; ++y)
        for (int x = 0; x < truth.cols; ++x)
            if (mask.at<uchar>(y, x) && valid.at<uchar>(y, x))
                errs.push_back(std::fabs(decoded.at<float>(y, x) - truth.at<float>(y, x)));
    ErrorStats s;
    s.count = static_cast<int>(errs.size());
    if (errs.empty()) return s;
    double sq = 0;
    for (double e : errs) sq += e * e;
    s.rms = std::sqrt(sq / errs.size());
    std::sort(errs.begin(), errs.end());
    s.max = errs.back();
    s.p99 = errs[static_cast<size_t>(0.99 * (errs.size() - 1))];
    return s;
}

}  // namespace sl::test
