// Accuracy of a measured point cloud against the virtual scanner's ground truth: depth
// error statistics over ground-truth-valid pixels, completeness and outlier rate.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "core/calibration/calibration_data.h"
#include "core/sim/virtual_scanner.h"

namespace sl::sim {

struct DepthErrorStats {
    int truthValid = 0;       // ground-truth-valid pixels (mask != 0)
    int compared = 0;         // measured points matched to a ground-truth-valid pixel
    int spurious = 0;         // finite measured points where the truth has no valid surface
    double rmsMm = 0;         // RMS of (measured z - true z) over the compared points
    double rmsInlierMm = 0;   // same, over points with |error| <= outlierThresholdMm
    double meanMm = 0;        // mean signed error (bias)
    double p95Mm = 0;         // 95th percentile of |error|
    double completeness = 0;  // compared / truthValid, in percent
    double outlierRate = 0;   // percent of compared points with |error| > outlierThresholdMm
    double outlierThresholdMm = 1.0;

    // "rms_mm: ...\n..." one key per line.
    std::string report() const;
};

// Organised cloud on the camera grid (CV_32FC3, NaN invalid), same size as the truth: each
// pixel is compared with the same pixel.
DepthErrorStats evaluateOrganised(const cv::Mat& xyz, const GroundTruth& truth,
                                  double outlierThresholdMm = 1.0);

// Any cloud (e.g. a PLY's finite points, one row): each point is projected into the camera
// (with its distortion) and compared with the truth depth interpolated at that position.
// Completeness counts the truth-valid pixels that received at least one point.
DepthErrorStats evaluateUnorganised(const cv::Mat& xyz, const GroundTruth& truth,
                                    const CalibrationData& calibration,
                                    double outlierThresholdMm = 1.0);

}  // namespace sl::sim
