// Triangulator: turns decoded projector coordinates into an organised point cloud in the
// camera frame (mm, NaN for invalid points, spec §2). Camera lens distortion is handled by
// per-pixel rays precomputed once per calibration on the *raw* camera grid, so `up`/`vp` are
// never resampled; projector distortion is optionally corrected (up or vp only: Newton steps
// on the depth along the ray; both: the measured pair undistorted by Newton steps). Both
// directions are intersected in closed form (least squares over two planes).
#pragma once

#include <memory>

#include <opencv2/core.hpp>

#include "core/calibration/calibration_data.h"
#include "core/codec/codec.h"

namespace sl {

// The core's point cloud: organised on the camera grid.
struct PointCloud {
    cv::Mat xyz;      // CV_32FC3, h x w, mm, camera frame, (NaN, NaN, NaN) where invalid
    cv::Mat shading;  // CV_8U, h x w, the point colour (grey)

    cv::Size size() const { return xyz.size(); }
    int countValid() const;
};

struct TriangulatorOptions {
    bool correctProjectorDistortion = false;
    // Up only: Newton steps from the plane of the measured column (2: a few µm even with
    // k1 = −0.15); 1..3. Vp only takes two steps more (its start is further off).
    int projectorDistortionIterations = 2;
    // Points outside this depth range (mm) are marked invalid (guards against points behind
    // the camera and near-parallel ray/plane intersections).
    float minDepth = 1.0f;
    float maxDepth = 1.0e5f;
    // With both up and vp: a decoded (up, vp) pair must lie on the camera pixel's epipolar
    // line; points whose pair is farther from it than this (projector pixels) are invalid.
    // This catches an unwrapping error in one of the two directions.
    float maxEpipolarError = 3.0f;
};

class Triangulator {
public:
    explicit Triangulator(const CalibrationData& calibration, const TriangulatorOptions& = {});
    ~Triangulator();
    Triangulator(Triangulator&&) noexcept;
    Triangulator& operator=(Triangulator&&) noexcept;

    // Uses up, vp or both, whichever `maps` holds. Throws FrameError when the map size differs
    // from the calibration's frame size or no coordinate map is present.
    PointCloud triangulate(const DecodedMaps& maps) const;
    // Same, writing into `out` (reuses its buffers when the size matches).
    void triangulate(const DecodedMaps& maps, PointCloud& out) const;

    const CalibrationData& calibration() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace sl
