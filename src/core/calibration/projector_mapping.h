// Maps camera feature points into the projector by fitting a local model to the decoded
// projector coordinates (up, vp) around each point (spec §3.3, with its defects fixed: the
// window bounds are exclusive and clipped, and a skipped point never shifts the pairing of
// the others — each point's result stays at its own index).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/codec/codec.h"

namespace sl {

enum class ProjectorMappingMethod {
    LocalHomography,  // homography camera -> projector fitted in the window (default)
    Rbf,              // Gaussian RBF with an affine term, evaluated at the point
};

enum class RobustFit { LMedS, Ransac, LeastSquares };

// "homography"/"homographies", "rbf"; "lmeds", "ransac", "lsq". Throw CalibrationError.
ProjectorMappingMethod parseMappingMethod(const std::string& text);
RobustFit parseRobustFit(const std::string& text);
std::string toString(ProjectorMappingMethod m);
std::string toString(RobustFit f);

struct ProjectorMappingOptions {
    ProjectorMappingMethod method = ProjectorMappingMethod::LocalHomography;
    RobustFit robust = RobustFit::LMedS;
    // Pixels (u, v) with (u - x)² + (v - y)² < radius² and a valid mask are used.
    double windowRadius = 10.0;
    int minPixels = 10;             // fewer valid pixels: the point is skipped
    double minInlierFraction = 0.9; // robust fits: fewer inliers: the point is skipped
    double ransacThreshold = 2.0;   // projector px, RANSAC only (decoding noise is ~0.5 px)
    double rbfShape = 0.2;          // psi(r²) = exp(-shape · r²), r in camera px
    double rbfLambda = 100.0;       // added to the kernel diagonal (smoothing)
};

// For every camera point, its projector position, or nullopt when its neighbourhood is
// unusable (too few valid pixels, a failed or poorly supported fit). Needs maps.up and
// maps.vp. Runs in parallel over the points.
std::vector<std::optional<cv::Point2f>> mapToProjector(const DecodedMaps& maps,
                                                       const std::vector<cv::Point2f>& points,
                                                       const ProjectorMappingOptions& options);

}  // namespace sl
