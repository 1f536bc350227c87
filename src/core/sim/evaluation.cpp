#include "core/sim/evaluation.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

namespace sl::sim {

namespace {

DepthErrorStats summarise(std::vector<double>& errors, int truthValid, int covered, int spurious,
                          double threshold) {
    DepthErrorStats s;
    s.truthValid = truthValid;
    s.compared = static_cast<int>(errors.size());
    s.spurious = spurious;
    s.outlierThresholdMm = threshold;
    s.completeness = truthValid > 0 ? 100.0 * covered / truthValid : 0.0;
    if (errors.empty()) return s;
    double sum2 = 0, sum = 0, in2 = 0;
    int inliers = 0, outliers = 0;
    for (double e : errors) {
        sum += e;
        sum2 += e * e;
        if (std::abs(e) > threshold) {
            ++outliers;
        } else {
            in2 += e * e;
            ++inliers;
        }
    }
    s.meanMm = sum / errors.size();
    s.rmsMm = std::sqrt(sum2 / errors.size());
    s.rmsInlierMm = inliers > 0 ? std::sqrt(in2 / inliers) : 0.0;
    s.outlierRate = 100.0 * outliers / errors.size();
    for (double& e : errors) e = std::abs(e);
    const size_t k =
        std::min(errors.size() - 1, static_cast<size_t>(std::ceil(0.95 * errors.size())) - 1);
    std::nth_element(errors.begin(), errors.begin() + k, errors.end());
    s.p95Mm = errors[k];
    return s;
}

}  // namespace

std::string DepthErrorStats::report() const {
    std::ostringstream o;
    o.setf(std::ios::fixed);
    o.precision(4);
    o << "truth_valid_pixels: " << truthValid << "\n"
      << "points_compared: " << compared << "\n"
      << "rms_mm: " << rmsMm << "\n"
      << "rms_inlier_mm: " << rmsInlierMm << "\n"
      << "mean_mm: " << meanMm << "\n"
      << "p95_mm: " << p95Mm << "\n";
    o.precision(2);
    o << "completeness_percent: " << completeness << "\n"
      << "outlier_percent: " << outlierRate << "  (|error| > " << outlierThresholdMm << " mm)\n"
      << "spurious_points: " << spurious << "\n";
    return o.str();
}

DepthErrorStats evaluateOrganised(const cv::Mat& xyz, const GroundTruth& truth, double threshold) {
    if (xyz.type() != CV_32FC3) throw SimError("evaluation: the cloud must be CV_32FC3");
    if (xyz.size() != truth.depth.size())
        throw SimError("evaluation: organised cloud is " + std::to_string(xyz.cols) + "x" +
                       std::to_string(xyz.rows) + " but the ground truth is " +
                       std::to_string(truth.depth.cols) + "x" + std::to_string(truth.depth.rows));
    std::vector<double> errors;
    int valid = 0, spurious = 0;
    for (int y = 0; y < xyz.rows; ++y) {
        const cv::Vec3f* p = xyz.ptr<cv::Vec3f>(y);
        const float* z = truth.depth.ptr<float>(y);
        const std::uint8_t* m = truth.mask.ptr<std::uint8_t>(y);
        for (int x = 0; x < xyz.cols; ++x) {
            const bool measured = std::isfinite(p[x][2]);
            if (!m[x]) {
                spurious += measured;
                continue;
            }
            ++valid;
            if (measured) errors.push_back(double(p[x][2]) - z[x]);
        }
    }
    const int covered = static_cast<int>(errors.size());
    return summarise(errors, valid, covered, spurious, threshold);
}

DepthErrorStats evaluateUnorganised(const cv::Mat& xyzIn, const GroundTruth& truth,
                                    const CalibrationData& cal, double threshold) {
    if (xyzIn.type() != CV_32FC3) throw SimError("evaluation: the cloud must be CV_32FC3");
    const cv::Mat xyz = xyzIn.isContinuous() ? xyzIn : xyzIn.clone();
    const int w = truth.depth.cols, h = truth.depth.rows;
    cv::Mat covered(h, w, CV_8U, cv::Scalar(0));
    std::vector<double> errors;
    int spurious = 0;
    const cv::Vec3f* p = xyz.ptr<cv::Vec3f>(0);
    for (size_t i = 0; i < xyz.total(); ++i) {
        if (!std::isfinite(p[i][0]) || !std::isfinite(p[i][1]) || !std::isfinite(p[i][2])) continue;
        cv::Point2d q;
        if (!projectPoint(cal.Kc, cal.kc, {p[i][0], p[i][1], p[i][2]}, q) || q.x < 0 || q.y < 0 ||
            q.x > w - 1 || q.y > h - 1) {
            ++spurious;
            continue;
        }
        const int xi = static_cast<int>(std::lround(q.x)), yi = static_cast<int>(std::lround(q.y));
        if (!truth.mask.at<std::uint8_t>(yi, xi)) {
            ++spurious;
            continue;
        }
        // Truth depth interpolated at the projection, when the 2x2 neighbourhood is one
        // continuous surface; otherwise the nearest pixel's depth.
        const int x0 = std::min(static_cast<int>(q.x), w - 2),
                  y0 = std::min(static_cast<int>(q.y), h - 2);
        const double fx = q.x - x0, fy = q.y - y0;
        const float z00 = truth.depth.at<float>(y0, x0), z01 = truth.depth.at<float>(y0, x0 + 1);
        const float z10 = truth.depth.at<float>(y0 + 1, x0),
                    z11 = truth.depth.at<float>(y0 + 1, x0 + 1);
        double zt = truth.depth.at<float>(yi, xi);
        const float lo = std::min({z00, z01, z10, z11}), hi = std::max({z00, z01, z10, z11});
        if (std::isfinite(lo) && std::isfinite(hi) && hi - lo < 2.0f)
            zt = (1 - fy) * ((1 - fx) * z00 + fx * z01) + fy * ((1 - fx) * z10 + fx * z11);
        errors.push_back(double(p[i][2]) - zt);
        covered.at<std::uint8_t>(yi, xi) = 1;
    }
    cv::Mat both;
    cv::bitwise_and(covered, truth.mask, both);
    return summarise(errors, cv::countNonZero(truth.mask), cv::countNonZero(both), spurious,
                     threshold);
}

}  // namespace sl::sim
