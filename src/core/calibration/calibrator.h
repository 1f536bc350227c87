// Calibrator: projector-camera calibration from captured Calibration-codec sequences (spec §3).
// Each view (one 12-frame sequence, both directions) is decoded, the target is detected in the
// shading image, every target point is mapped into the projector through the decoded up/vp,
// and then the camera, the projector (as an inverse camera) and the stereo extrinsics are
// solved with OpenCV. Views that fail say why and are left out; the others still calibrate.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/calibration/calibration_data.h"
#include "core/calibration/projector_mapping.h"
#include "core/calibration/target.h"
#include "core/codec/codec.h"

namespace sl {

// OpenCV calibration flags; the defaults are those of spec §3.4.
struct CalibrationFlags {
    int camera;     // FIX_ASPECT_RATIO | FIX_PRINCIPAL_POINT | FIX_K2 | FIX_K3 | ZERO_TANGENT_DIST
    int projector;  // FIX_ASPECT_RATIO | FIX_K3
    int stereo;     // FIX_INTRINSIC
    int cameraIterations = 50;
    int projectorIterations = 50;
    int stereoIterations = 100;
    CalibrationFlags();
};

// Parses a flag list such as "fix_aspect_ratio,fix_k3,zero_tangent_dist" (OpenCV names
// without the CALIB_ prefix, case-insensitive; "none" for 0). Throws CalibrationError.
int parseCalibrationFlags(const std::string& text);
std::string calibrationFlagsToString(int flags);

struct CalibratorOptions {
    TargetSpec target;
    cv::Size screenSize;  // projector pattern space W x H (must be set)
    ProjectorMappingOptions mapping;
    CalibrationFlags flags;
    // Outlier views: after a solve, the view with the largest camera or projector RMS is
    // dropped and the solve repeated while that error exceeds both outlierFactor x the median
    // view error and outlierMinError (px), and more than minViews views remain.
    bool rejectOutliers = true;
    double outlierFactor = 3.0;
    double outlierMinError = 0.5;
    int minViews = 3;
    // A view needs this many points that map into the projector.
    int minPointsPerView = 10;
};

enum class ViewStatus {
    Pending,          // not processed yet
    Unreadable,       // frames could not be read / wrong count / wrong size
    TargetNotFound,
    TooFewPoints,     // target found but too few points mapped into the projector
    Detected,         // ready to calibrate
    Used,             // used in the final solve
    Rejected,         // dropped as an outlier
    Disabled,         // switched off by the user
};
std::string toString(ViewStatus s);

struct CalibrationView {
    std::string name;
    ViewStatus status = ViewStatus::Pending;
    bool enabled = true;
    std::string message;  // why it failed / notes
    cv::Mat shading;      // for display (CV_8U)
    TargetDetection detection;
    int mappedPoints = 0;
    // Points that map into the projector, paired by index:
    std::vector<cv::Point3f> objectPoints;
    std::vector<cv::Point2f> cameraPoints, projectorPoints;
    // After calibration (mono solves): reprojections and per-view RMS errors (px).
    std::vector<cv::Point2f> cameraReprojected, projectorReprojected;
    double cameraError = -1, projectorError = -1, stereoError = -1;
};

struct CalibrationResult {
    CalibrationData data;
    std::vector<CalibrationView> views;
    // Standard deviations (OpenCV order: fx fy cx cy k1 k2 p1 p2 k3), from the mono solves.
    std::vector<double> cameraStdDev, projectorStdDev;
    // Stereo rotation vector (rad) and translation (mm) std devs, from the stereo Jacobian.
    cv::Vec3d rotationStdDev{0, 0, 0}, translationStdDev{0, 0, 0};
    std::vector<std::string> notes;  // rejected views, swapped boards, ...
    CalibratorOptions options;

    int usedViews() const;
    // Text report: date, intrinsics with std devs, per-view errors, stereo, notes.
    std::string report() const;
    // The view's shading with detected points (circles), and residual arrows from the detected
    // to the reprojected position magnified `magnification` times: camera green, projector
    // orange. BGR 8-bit. Empty for a view without detection.
    cv::Mat residualImage(size_t view, double magnification = 10.0) const;
};

// Progress: fraction done in [0, 1] and the current stage.
using CalibrationProgress = std::function<void(double fraction, const std::string& stage)>;

class Calibrator {
public:
    explicit Calibrator(CalibratorOptions options);
    ~Calibrator();

    const CalibratorOptions& options() const { return options_; }

    // Adds a captured sequence (kept until processed). Returns the view index.
    size_t addSequence(FrameSequence frames, const std::string& name);
    // Reads a sequence folder (either layout); a read error makes an Unreadable view with the
    // message, never an exception.
    size_t addSequenceFolder(const std::string& dir);
    // Adds already decoded maps (up, vp, mask, shading).
    size_t addDecoded(const DecodedMaps& maps, const std::string& name);

    void setEnabled(size_t view, bool enabled);
    const std::vector<CalibrationView>& views() const { return views_; }

    // Decodes and detects every pending view (in parallel over the points). Never throws for
    // a bad view.
    void processViews(const CalibrationProgress& progress = {});
    // processViews, then the solves. Throws CalibrationError when fewer than minViews views
    // are usable, naming each failed view and why.
    CalibrationResult calibrate(const CalibrationProgress& progress = {});

private:
    void processView(size_t i);
    struct Pending;
    CalibratorOptions options_;
    std::vector<CalibrationView> views_;
    std::vector<std::unique_ptr<Pending>> pending_;
    cv::Size frameSize_;
};

}  // namespace sl
