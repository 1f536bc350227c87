// The application's settings: one QSettings store, one struct. Every key has a working
// default on a fresh install (the virtual scanner with the shipped default rig); a stored
// value that is missing is silently defaulted, one that is invalid falls back to the default
// with a warning in the log naming the key and the rejected value.
#pragma once

#include <QSettings>
#include <QString>
#include <memory>
#include <string>

#include "core/codec/codec.h"
#include "devices/camera.h"

namespace sl::app {

// Key names. Where the original application had a key for the same thing it is kept, so old
// configurations still read (including its spelling of "aquisition").
namespace keys {
inline constexpr const char* codec = "pattern/mode";
inline constexpr const char* direction = "pattern/direction";
inline constexpr const char* cameraBackend = "camera/backend";
inline constexpr const char* cameraId = "camera/id";
inline constexpr const char* shutter = "camera/shutter";
inline constexpr const char* gain = "camera/gain";
inline constexpr const char* projectorBackend = "projector/backend";
inline constexpr const char* projectorId = "projector/id";
inline constexpr const char* triggerMode = "trigger/mode";
inline constexpr const char* triggerDelay = "trigger/delay";
inline constexpr const char* triggerShift = "trigger/shift";
inline constexpr const char* acquisition = "aquisition";
inline constexpr const char* writeFrames = "writeToDisk/frames";
inline constexpr const char* writeClouds = "writeToDisk/pointclouds";
inline constexpr const char* outputFolder = "writeToDisk/folder";
inline constexpr const char* calibrationPath = "calibration/path";
inline constexpr const char* updateClouds = "view/updatePointClouds";
inline constexpr const char* colorBy = "view/colorBy";
inline constexpr const char* maxDisplayPoints = "view/maxDisplayPoints";
inline constexpr const char* correctProjectorDistortion = "triangulation/correctProjectorDistortion";
}  // namespace keys

struct AppSettings {
    std::string codec = "PhaseShift2x3";
    CodecDir direction = CodecDir::Horizontal;
    std::string cameraBackend = "virtual";
    std::string cameraId = "default";
    double shutterMs = 16.666;
    double gain = 0.0;
    std::string projectorBackend = "virtual";
    std::string projectorId = "default";
    TriggerMode triggerMode = TriggerMode::Software;
    // Software trigger: wait after showing a pattern before exposing (projector latency). The
    // virtual projector shows a pattern synchronously, so the default is no wait.
    int triggerDelayMs = 0;
    // Hardware trigger: frame i is stored at (i + N - shift) mod N.
    int triggerShift = 0;
    bool continuous = true;
    bool writeFrames = false;
    bool writeClouds = false;
    QString outputFolder;     // default: <Documents>/SLStudio
    QString calibrationPath;  // empty: the default virtual rig's calibration
    bool updateClouds = true;
    bool colorByDepth = false;
    int maxDisplayPoints = 0;  // 0: automatic (decimate on software OpenGL)
    // Refine points with the projector lens distortion kp (no effect when kp = 0).
    bool correctProjectorDistortion = true;

    // Reads every key from `s`, logging a warning for each invalid stored value.
    static AppSettings load(QSettings& s);
    // Writes every key.
    void save(QSettings& s) const;

    // The calibration file to use: calibrationPath, or the default rig's calibration.xml.
    std::string effectiveCalibrationPath() const;
};

// The application's one settings store (organisation/application names of QCoreApplication).
std::unique_ptr<QSettings> openSettings();

// Folder of the default virtual rig (calibration.xml and scene), empty when not available.
std::string defaultRigDir();

QString defaultOutputFolder();

}  // namespace sl::app
