// Small scene/rig builders shared by the simulator tests.
#pragma once

#include "core/sim/virtual_scanner.h"

namespace sl::sim::test {

// The shipped default rig with noise off (quantisation stays).
inline VirtualRig noiseFreeRig() {
    VirtualRig rig = VirtualRig::loadDefault();
    rig.radiometry.noise = false;
    return rig;
}

// A fronto-parallel plane at depth z (unbounded), uniform albedo.
inline Scene planeScene(double z, double albedo = 0.7) {
    Scene s;
    s.surfaces.push_back(
        Surface::plane(Pose{cv::Matx33d::eye(), {0, 0, z}}, 0, 0, Albedo::uniform(albedo)));
    return s;
}

// Pixels where `m` is non-zero.
inline int count(const cv::Mat& m) {
    return cv::countNonZero(m);
}

}  // namespace sl::sim::test
