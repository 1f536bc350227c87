// The shipped default virtual rig (default noise) looking at a fronto-parallel plane of albedo
// 0.7, with a triangulator that corrects the projector's lens distortion, and the depth error
// of a cloud against the renderer's ground truth. Shared by the virtual-scanner accuracy tests.
#pragma once

#include <cmath>

#include "core/sim/virtual_scanner.h"
#include "core/triangulation/triangulator.h"

namespace sl::test {

struct PlaneRig {
    sim::VirtualScanner scanner;
    Triangulator tri;
};

inline PlaneRig* makePlaneRig(double distanceMm) {
    sim::VirtualRig vr = sim::VirtualRig::loadDefault();
    sim::Scene scene;
    scene.surfaces.push_back(sim::Surface::plane(sim::Pose{cv::Matx33d::eye(), {0, 0, distanceMm}}, 0, 0,
                                                 sim::Albedo::uniform(0.7)));
    const CalibrationData cal = vr.calibration;
    TriangulatorOptions opt;
    opt.correctProjectorDistortion = true;  // the default rig has a projector lens distortion
    return new PlaneRig{sim::VirtualScanner(std::move(vr), std::move(scene)), Triangulator(cal, opt)};
}

struct DepthError {
    double rmsMm = 0;
    long valid = 0;   // lit pixels reconstructed
    long lit = 0;     // ground-truth pixels lit by the projector
    long beyond1mm = 0;
    double completeness() const { return lit ? double(valid) / lit : 0.0; }
};

inline DepthError depthError(const PointCloud& cloud, const sim::GroundTruth& gt) {
    DepthError e;
    double ss = 0;
    for (int y = 0; y < gt.mask.rows; ++y)
        for (int x = 0; x < gt.mask.cols; ++x) {
            if (!gt.mask.at<uchar>(y, x)) continue;
            ++e.lit;
            const float z = cloud.xyz.at<cv::Vec3f>(y, x)[2];
            if (!std::isfinite(z)) continue;
            const double d = z - gt.depth.at<float>(y, x);
            ss += d * d;
            e.beyond1mm += std::abs(d) > 1.0;
            ++e.valid;
        }
    e.rmsMm = e.valid ? std::sqrt(ss / e.valid) : 0.0;
    return e;
}

}  // namespace sl::test
