// Synthetic camera frames for codec tests: every camera pixel looks at a known projector
// position (u, v); a frame is the codec's full pattern sampled bilinearly there (double
// precision, pixel centres at integer coordinates), passed through a simple radiometric model
// (ambient + gain·pattern, optional projector gamma, optional clipped highlights) and rounded
// to 8 bits. No renderer is involved, so the ground truth is exact.
#pragma once

#include <cmath>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "core/codec/codec.h"

namespace sl::test {

struct SyntheticView {
    cv::Mat u, v;  // CV_64F projector coordinates per camera pixel
    // Optional second surface for mixed pixels: frame = (1-w)·sample(u,v) + w·sample(u2,v2).
    cv::Mat u2, v2, mix;  // CV_64F, mix in [0,1]; empty when unused
};

struct Radiometry {
    double ambient = 10.0;
    double gain = 0.9;
    double gamma = 1.0;            // applied to the pattern value (0..255) before the gain
    double saturatedFraction = 0;  // pixels whose gain is multiplied by 6 (clipped highlights)
    unsigned seed = 1;
    double noiseSigma = 0;         // additive Gaussian noise, grey levels
};

// The default test view: a slightly tilted, smooth mapping that stays inside a 912 x 570
// projector (u in about 100..720, v in about 50..520) on a 640 x 480 camera.
inline SyntheticView planeView(int w = 640, int h = 480) {
    SyntheticView s;
    s.u.create(h, w, CV_64F);
    s.v.create(h, w, CV_64F);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            s.u.at<double>(y, x) = 100.3 + 0.9 * x + 0.05 * y + 4e-5 * x * y;
            s.v.at<double>(y, x) = 50.7 + 0.03 * x + 0.93 * y + 3e-5 * x * x;
        }
    return s;
}

inline double sampleBilinear(const cv::Mat& p, double x, double y) {
    x = std::min(std::max(x, 0.0), p.cols - 1.0);
    y = std::min(std::max(y, 0.0), p.rows - 1.0);
    const int x0 = std::min(static_cast<int>(x), p.cols - 2 < 0 ? 0 : p.cols - 2);
    const int y0 = std::min(static_cast<int>(y), p.rows - 2 < 0 ? 0 : p.rows - 2);
    const int x1 = std::min(x0 + 1, p.cols - 1), y1 = std::min(y0 + 1, p.rows - 1);
    const double fx = x - x0, fy = y - y0;
    auto at = [&](int yy, int xx) { return static_cast<double>(p.at<uchar>(yy, xx)); };
    return (1 - fy) * ((1 - fx) * at(y0, x0) + fx * at(y0, x1)) +
           fy * ((1 - fx) * at(y1, x0) + fx * at(y1, x1));
}

inline FrameSequence renderFrames(const Encoder& enc, const SyntheticView& view,
                                  const Radiometry& rad = {}) {
    const int h = view.u.rows, w = view.u.cols;
    cv::Mat gain(h, w, CV_64F, cv::Scalar(rad.gain));
    std::mt19937 rng(rad.seed);
    if (rad.saturatedFraction > 0) {
        std::uniform_real_distribution<double> uni(0, 1);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                if (uni(rng) < rad.saturatedFraction) gain.at<double>(y, x) = rad.gain * 6;
    }
    std::normal_distribution<double> noise(0.0, rad.noiseSigma > 0 ? rad.noiseSigma : 1.0);
    FrameSequence frames;
    for (int k = 0; k < enc.numPatterns(); ++k) {
        const cv::Mat p = enc.fullPattern(k);
        cv::Mat f(h, w, CV_8U);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                double s = sampleBilinear(p, view.u.at<double>(y, x), view.v.at<double>(y, x));
                if (!view.mix.empty()) {
                    const double m = view.mix.at<double>(y, x);
                    if (m > 0)
                        s = (1 - m) * s + m * sampleBilinear(p, view.u2.at<double>(y, x),
                                                             view.v2.at<double>(y, x));
                }
                if (rad.gamma != 1.0) s = 255.0 * std::pow(s / 255.0, rad.gamma);
                double val = rad.ambient + gain.at<double>(y, x) * s;
                if (rad.noiseSigma > 0) val += noise(rng);
                f.at<uchar>(y, x) = cv::saturate_cast<uchar>(val);
            }
        frames.push_back(f);
    }
    return frames;
}

struct CoordError {
    double rms = 0, maxAbs = 0;
    long valid = 0, total = 0, bad = 0;  // bad: |error| > badThreshold
    double completeness() const { return total ? double(valid) / total : 0; }
};

// Compares a decoded coordinate map against the truth over `mask`, within `region` (CV_8U,
// empty = everywhere).
inline CoordError compareCoord(const cv::Mat& decoded, const cv::Mat& truth, const cv::Mat& mask,
                               double badThreshold, const cv::Mat& region = cv::Mat()) {
    CoordError e;
    double ss = 0;
    for (int y = 0; y < truth.rows; ++y)
        for (int x = 0; x < truth.cols; ++x) {
            if (!region.empty() && !region.at<uchar>(y, x)) continue;
            ++e.total;
            if (!mask.at<uchar>(y, x)) continue;
            ++e.valid;
            const double d = decoded.at<float>(y, x) - truth.at<double>(y, x);
            ss += d * d;
            e.maxAbs = std::max(e.maxAbs, std::abs(d));
            if (std::abs(d) > badThreshold) ++e.bad;
        }
    e.rms = e.valid ? std::sqrt(ss / e.valid) : 0;
    return e;
}

}  // namespace sl::test
