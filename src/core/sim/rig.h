// The virtual rig: the geometry of a camera/projector pair (exactly what calibration.xml
// holds) plus the radiometric parameters a calibration does not describe (exposure, gain,
// noise, projector response, ambient light). The lens functions here are the single
// definition of the Brown model used by the whole simulator.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

#include "core/calibration/calibration_data.h"
#include "core/error.h"

namespace sl::sim {

// A rig or scene description is missing, malformed or holds impossible values.
class SimError : public Error {
  public:
    using Error::Error;
};

// Camera sensor and exposure. Signal model (per pixel, before quantisation):
//   S   = responsivity * exposureMs * albedo * (ambient + projector irradiance)   [DN at 0 dB]
//   DN  = gain * (S + shot) + read + blackLevel,  shot ~ N(0, S / electronsPerDn)
// then rounded and clamped to [0, 255] (8-bit, saturating).
struct CameraRadiometry {
    double exposureMs = 16.666;    // shutter time
    double gainDb = 0.0;           // analogue gain, 20*log10
    double responsivity = 12.5;    // DN per ms for albedo 1 under full projector white, 0 dB
    double electronsPerDn = 40.0;  // conversion gain at 0 dB (sets the shot noise)
    double readNoiseDn = 0.7;      // read noise standard deviation, DN
    double blackLevelDn = 3.0;     // sensor offset, DN
    double defocusSigmaPx = 0.0;   // Gaussian blur of the optical image (0 = sharp)

    double gainLinear() const;
};

// Projector light output. A pattern value p in [0,255] emits
//   L(p) = blackLevel + (1 - blackLevel) * (p/255)^gamma   (relative to full white)
// and the irradiance on a surface is brightness * L * cos(incidence) * (d0/d)^2 with
// d0 = falloffReferenceMm (no distance falloff when d0 <= 0).
struct ProjectorRadiometry {
    double gamma = 1.0;
    double blackLevel = 0.01;
    double brightness = 1.0;
    double falloffReferenceMm = 600.0;
};

struct RigRadiometry {
    CameraRadiometry camera;
    ProjectorRadiometry projector;
    double ambient = 0.03;   // diffuse ambient irradiance relative to projector full white
    bool noise = true;       // shot and read noise on/off (quantisation always applies)
    std::uint64_t seed = 1;  // noise seed; frames are a pure function of (seed, frame index)
};

struct VirtualRig {
    CalibrationData calibration;  // geometry: Kc, kc, Kp, kp, Rp, Tp, frame and screen sizes
    RigRadiometry radiometry;

    // Loads a rig. `path` is either a rig .yml file (its key `calibration` names the
    // calibration.xml, relative to the .yml) or a folder holding `calibration.xml` (or
    // `default_calibration.xml`) and optionally `rig.yml` / `default_rig.yml`.
    // Throws SimError / CalibrationError naming the file and the problem.
    static VirtualRig load(const std::string& path);
    // Loads the geometry from `calibrationXml` and the radiometry from `rigYml` (may be empty:
    // defaults).
    static VirtualRig load(const std::string& calibrationXml, const std::string& rigYml);
    // The shipped default rig (defaultRigDir()).
    static VirtualRig loadDefault();

    // Writes `<dir>/calibration.xml` and `<dir>/rig.yml` (which references the former).
    void save(const std::string& dir) const;
    // Reads / writes only the radiometry .yml (atomic write).
    static RigRadiometry loadRadiometry(const std::string& rigYml);
    static void saveRadiometry(const RigRadiometry& r, const std::string& rigYml,
                               const std::string& calibrationRef = "calibration.xml");

    // Throws SimError (prefixed by `what`) for values that cannot describe a rig.
    void validate(const std::string& what) const;

    cv::Size cameraSize() const { return calibration.frameSize(); }
    cv::Size projectorSize() const { return calibration.screenSize(); }
    // Projector centre in the camera frame (mm): -Rp^T Tp.
    cv::Vec3d projectorCentre() const;
};

// Where the shipped rig and scene live: $SLSTUDIO_RESOURCES/virtual if that variable is set,
// else <SLSTUDIO_RESOURCE_DIR>/virtual (the build-time resource folder).
std::string defaultRigDir();
std::string defaultRigFile();    // defaultRigDir()/default_rig.yml
std::string defaultSceneFile();  // defaultRigDir()/default_scene.yml

// ---- Lens model (Brown / OpenCV: k1 k2 p1 p2 k3) -----------------------------------------
using Distortion = cv::Vec<double, 5>;

// Normalised undistorted (x, y) -> normalised distorted coordinates.
cv::Point2d distortNormalized(const Distortion& k, const cv::Point2d& x);
// Inverse of distortNormalized by Newton iteration on the analytic Jacobian; converges to
// ~1e-14 for any distortion that is invertible in the field of view. Returns false if it did
// not converge (the pixel then has no ray).
bool undistortNormalized(const Distortion& k, const cv::Point2d& distorted, cv::Point2d& out);

// Pixel (K, distortion) -> unit ray in the lens frame; false if not invertible.
bool pixelToRay(const cv::Matx33d& K, const Distortion& k, const cv::Point2d& pixel,
                cv::Vec3d& ray);
// Point in the lens frame -> pixel (with distortion); false if behind the lens.
bool projectPoint(const cv::Matx33d& K, const Distortion& k, const cv::Vec3d& X,
                  cv::Point2d& pixel);

}  // namespace sl::sim
