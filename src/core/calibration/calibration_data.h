// CalibrationData: the camera/projector rig parameters and the `calibration.xml` format of
// spec §3.6 (OpenCV FileStorage XML, float matrices, exact key names).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

namespace sl {

struct CalibrationData {
    cv::Matx33d Kc = cv::Matx33d::eye();   // camera intrinsics, camera pixels
    cv::Vec<double, 5> kc = {0, 0, 0, 0, 0};  // camera distortion k1 k2 p1 p2 k3
    cv::Matx33d Kp = cv::Matx33d::eye();   // projector intrinsics, pattern pixels
    cv::Vec<double, 5> kp = {0, 0, 0, 0, 0};  // projector distortion
    cv::Matx33d Rp = cv::Matx33d::eye();   // rotation camera -> projector
    cv::Vec3d Tp = {0, 0, 0};              // translation camera -> projector, mm
    double cam_error = 0, proj_error = 0, stereo_error = 0;  // RMS reprojection errors, px
    int frameWidth = 0, frameHeight = 0;   // camera frame size
    int screenResX = 0, screenResY = 0;    // projector pattern space (W x H)

    // Optional extras (written when set, ignored by the original).
    std::string calibrationDate;
    // Further optional keys written after the standard ones, e.g. the calibrator's standard
    // deviations (name -> matrix); not read back.
    std::vector<std::pair<std::string, cv::Mat>> extraKeys;

    cv::Size frameSize() const { return {frameWidth, frameHeight}; }
    cv::Size screenSize() const { return {screenResX, screenResY}; }

    // Reads `path`. Throws CalibrationError naming the file and the key for a missing key, a
    // wrong matrix shape, a non-finite value or non-positive sizes.
    static CalibrationData load(const std::string& path);
    // Writes `path` atomically (temporary file + rename). Throws CalibrationError.
    void save(const std::string& path) const;

    // Exports of spec §3.7.
    void exportSlcalib(const std::string& path) const;
    void exportMatlab(const std::string& path) const;
    // Chooses the format by extension (.xml, .slcalib, .m).
    void exportAs(const std::string& path) const;

    // Throws CalibrationError (prefixed with `what`) if the values cannot describe a rig.
    void validate(const std::string& what) const;
};

}  // namespace sl
