// Virtual calibration sets: the virtual scanner renders a checkerboard or circle-grid board at
// a series of poses in front of a (virtual) rig, each pose as one 12-frame Calibration-codec
// sequence, together with the rig's true parameters. Used to test the calibrator against
// ground truth and by `slstudio-cli simulate-calibration`.
#pragma once

#include <string>
#include <vector>

#include "core/calibration/calibration_data.h"
#include "core/calibration/target.h"
#include "core/codec/codec.h"
#include "core/sim/rig.h"
#include "core/sim/scene.h"

namespace sl {

struct VirtualCalibrationOptions {
    TargetSpec target;        // checkerboard or circles (rows x cols, spacing mm)
    int poses = 12;           // number of board poses (at least 3)
    double circleDiameter = 0;  // circles: diameter in mm (0 = 0.5 x spacing)
    // Board reflectance: light squares / background and dark squares / circles. Chosen so that
    // the default rig's exposure does not saturate the board (clipped fringes bias both the
    // shading image and the decoded phase).
    double light = 0.6;
    double dark = 0.12;
    bool background = true;   // a dim wall behind the board
    std::uint64_t seed = 1;   // noise seed
};

struct VirtualCalibrationSet {
    CalibrationData truth;                // the rig's geometry
    TargetSpec target;
    std::vector<sim::Pose> poses;         // board pose per view (board frame -> camera frame)
    std::vector<FrameSequence> sequences; // 12 frames each
    std::vector<std::string> names;       // "calseq1", ...

    // Writes <dir>/calseqN/frameSeq_XX.png, <dir>/true_calibration.xml and <dir>/poses.yml.
    // Throws FrameError / CalibrationError naming what failed.
    void save(const std::string& dir) const;
};

// Board poses spread over depth, tilt and in-plane rotation around the point where the
// camera and projector axes pass closest, each with the whole board seen by both.
std::vector<sim::Pose> virtualBoardPoses(const sim::VirtualRig& rig, const TargetSpec& target,
                                         int count);

// Renders the set with the rig's radiometry (noise included unless the rig disables it).
// Throws CalibrationError for an unsupported target (asymmetric circles) or too few poses.
VirtualCalibrationSet renderVirtualCalibrationSet(const sim::VirtualRig& rig,
                                                  const VirtualCalibrationOptions& options);

}  // namespace sl
