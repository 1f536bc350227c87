#include "core/sim/rig.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/io/point_cloud_io.h"  // writeFileAtomically

namespace fs = std::filesystem;

namespace sl::sim {

double CameraRadiometry::gainLinear() const {
    return std::pow(10.0, gainDb / 20.0);
}

// ---- resources ---------------------------------------------------------------------------

std::string defaultRigDir() {
    if (const char* env = std::getenv("SLSTUDIO_RESOURCES"); env && *env)
        return (fs::path(env) / "virtual").string();
    return (fs::path(SLSTUDIO_RESOURCE_DIR) / "virtual").string();
}
std::string defaultRigFile() {
    return (fs::path(defaultRigDir()) / "default_rig.yml").string();
}
std::string defaultSceneFile() {
    return (fs::path(defaultRigDir()) / "default_scene.yml").string();
}

// ---- lens model --------------------------------------------------------------------------

cv::Point2d distortNormalized(const Distortion& k, const cv::Point2d& p) {
    const double x = p.x, y = p.y;
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
    return {x * radial + 2.0 * k[2] * x * y + k[3] * (r2 + 2.0 * x * x),
            y * radial + k[2] * (r2 + 2.0 * y * y) + 2.0 * k[3] * x * y};
}

bool undistortNormalized(const Distortion& k, const cv::Point2d& target, cv::Point2d& out) {
    // Newton on f(x) = distort(x) - target with the analytic 2x2 Jacobian. The fixed-point
    // iteration OpenCV uses is slow (and can stall) for strong distortion; Newton reaches
    // machine precision in a handful of steps from x0 = target.
    double x = target.x, y = target.y;
    for (int it = 0; it < 50; ++it) {
        const double r2 = x * x + y * y;
        const double radial = 1.0 + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
        const double dradial = k[0] + r2 * (2.0 * k[1] + 3.0 * r2 * k[4]);  // d radial / d r2
        const double fx = x * radial + 2.0 * k[2] * x * y + k[3] * (r2 + 2.0 * x * x) - target.x;
        const double fy = y * radial + k[2] * (r2 + 2.0 * y * y) + 2.0 * k[3] * x * y - target.y;
        if (std::abs(fx) < 1e-15 && std::abs(fy) < 1e-15) break;
        const double a = radial + 2.0 * x * x * dradial + 2.0 * k[2] * y + 6.0 * k[3] * x;
        const double b = 2.0 * x * y * dradial + 2.0 * k[2] * x + 2.0 * k[3] * y;
        const double c = 2.0 * x * y * dradial + 2.0 * k[2] * x + 2.0 * k[3] * y;
        const double d = radial + 2.0 * y * y * dradial + 6.0 * k[2] * y + 2.0 * k[3] * x;
        const double det = a * d - b * c;
        if (!(std::abs(det) > 1e-12)) return false;  // fold of the distortion: no inverse
        x -= (d * fx - b * fy) / det;
        y -= (a * fy - c * fx) / det;
        if (!std::isfinite(x) || !std::isfinite(y)) return false;
    }
    const cv::Point2d check = distortNormalized(k, {x, y});
    if (std::abs(check.x - target.x) > 1e-10 || std::abs(check.y - target.y) > 1e-10) return false;
    out = {x, y};
    return true;
}

bool pixelToRay(const cv::Matx33d& K, const Distortion& k, const cv::Point2d& pixel,
                cv::Vec3d& ray) {
    // Full inverse of K (skew allowed).
    const cv::Vec3d n = K.inv() * cv::Vec3d(pixel.x, pixel.y, 1.0);
    cv::Point2d u;
    if (!undistortNormalized(k, {n[0] / n[2], n[1] / n[2]}, u)) return false;
    ray = cv::normalize(cv::Vec3d(u.x, u.y, 1.0));
    return true;
}

bool projectPoint(const cv::Matx33d& K, const Distortion& k, const cv::Vec3d& X,
                  cv::Point2d& pixel) {
    if (!(X[2] > 0)) return false;
    const cv::Point2d d = distortNormalized(k, {X[0] / X[2], X[1] / X[2]});
    const cv::Vec3d p = K * cv::Vec3d(d.x, d.y, 1.0);
    pixel = {p[0] / p[2], p[1] / p[2]};
    return true;
}

// ---- rig files ---------------------------------------------------------------------------

namespace {

double readDouble(const cv::FileNode& parent, const char* key, double fallback,
                  const std::string& file) {
    const cv::FileNode n = parent[key];
    if (n.empty()) return fallback;
    if (!n.isReal() && !n.isInt())
        throw SimError("rig file " + file + ": key '" + key + "' must be a number");
    const double v = static_cast<double>(n);
    if (!std::isfinite(v)) throw SimError("rig file " + file + ": key '" + key + "' is not finite");
    return v;
}

void requireRange(double v, double lo, double hi, const char* key, const std::string& file) {
    if (!(v >= lo && v <= hi)) {
        std::ostringstream s;
        s << "rig file " << file << ": " << key << " = " << v << " is outside [" << lo << ", " << hi
          << "]";
        throw SimError(s.str());
    }
}

std::string resolveCalibration(const std::string& rigYml) {
    cv::FileStorage fs;
    try {
        fs.open(rigYml, cv::FileStorage::READ);
    } catch (const cv::Exception& e) {
        throw SimError("rig file " + rigYml + ": cannot be parsed (" + e.err + ")");
    }
    if (!fs.isOpened()) throw SimError("rig file " + rigYml + ": cannot be opened");
    const cv::FileNode n = fs["calibration"];
    if (n.empty() || !n.isString())
        throw SimError("rig file " + rigYml +
                       ": missing key 'calibration' (path of the calibration.xml)");
    fs::path p(static_cast<std::string>(n));
    if (p.is_relative()) p = fs::path(rigYml).parent_path() / p;
    return p.string();
}

}  // namespace

RigRadiometry VirtualRig::loadRadiometry(const std::string& file) {
    RigRadiometry r;
    if (file.empty()) return r;
    std::error_code ec;
    if (!fs::is_regular_file(file, ec)) throw SimError("rig file " + file + ": not found");
    cv::FileStorage fs;
    try {
        fs.open(file, cv::FileStorage::READ);
    } catch (const cv::Exception& e) {
        throw SimError("rig file " + file + ": cannot be parsed (" + e.err + ")");
    }
    if (!fs.isOpened()) throw SimError("rig file " + file + ": cannot be parsed as YAML/XML");

    const cv::FileNode root = fs.root();
    const cv::FileNode cam = fs["camera"];
    const cv::FileNode proj = fs["projector"];
    if (!cam.empty() && !cam.isMap())
        throw SimError("rig file " + file + ": 'camera' must be a map");
    if (!proj.empty() && !proj.isMap())
        throw SimError("rig file " + file + ": 'projector' must be a map");

    CameraRadiometry& c = r.camera;
    if (!cam.empty()) {
        c.exposureMs = readDouble(cam, "exposure_ms", c.exposureMs, file);
        c.gainDb = readDouble(cam, "gain_db", c.gainDb, file);
        c.responsivity = readDouble(cam, "responsivity", c.responsivity, file);
        c.electronsPerDn = readDouble(cam, "electrons_per_dn", c.electronsPerDn, file);
        c.readNoiseDn = readDouble(cam, "read_noise_dn", c.readNoiseDn, file);
        c.blackLevelDn = readDouble(cam, "black_level_dn", c.blackLevelDn, file);
        c.defocusSigmaPx = readDouble(cam, "defocus_sigma_px", c.defocusSigmaPx, file);
    }
    ProjectorRadiometry& p = r.projector;
    if (!proj.empty()) {
        p.gamma = readDouble(proj, "gamma", p.gamma, file);
        p.blackLevel = readDouble(proj, "black_level", p.blackLevel, file);
        p.brightness = readDouble(proj, "brightness", p.brightness, file);
        p.falloffReferenceMm = readDouble(proj, "falloff_reference_mm", p.falloffReferenceMm, file);
    }
    r.ambient = readDouble(root, "ambient", r.ambient, file);
    r.noise = readDouble(root, "noise", r.noise ? 1 : 0, file) != 0;
    const double seed = readDouble(root, "seed", static_cast<double>(r.seed), file);
    requireRange(seed, 0, 9.0e15, "seed", file);
    r.seed = static_cast<std::uint64_t>(seed);

    requireRange(c.exposureMs, 1e-6, 1e6, "camera.exposure_ms", file);
    requireRange(c.gainDb, -40, 60, "camera.gain_db", file);
    requireRange(c.responsivity, 0, 1e9, "camera.responsivity", file);
    requireRange(c.electronsPerDn, 1e-3, 1e9, "camera.electrons_per_dn", file);
    requireRange(c.readNoiseDn, 0, 255, "camera.read_noise_dn", file);
    requireRange(c.blackLevelDn, 0, 255, "camera.black_level_dn", file);
    requireRange(c.defocusSigmaPx, 0, 50, "camera.defocus_sigma_px", file);
    requireRange(p.gamma, 0.05, 10, "projector.gamma", file);
    requireRange(p.blackLevel, 0, 1, "projector.black_level", file);
    requireRange(p.brightness, 0, 1e6, "projector.brightness", file);
    requireRange(p.falloffReferenceMm, 0, 1e7, "projector.falloff_reference_mm", file);
    requireRange(r.ambient, 0, 1e6, "ambient", file);
    return r;
}

void VirtualRig::saveRadiometry(const RigRadiometry& r, const std::string& file,
                                const std::string& calibrationRef) {
    writeFileAtomically(file, [&](const std::string& tmp) {
        std::ofstream out(tmp);
        if (!out) throw SimError("rig file " + file + ": cannot be written");
        out.precision(10);
        out << "%YAML:1.0\n---\n"
            << "# Virtual rig: geometry in the calibration file, radiometry below.\n"
            << "calibration: \"" << calibrationRef << "\"\n"
            << "camera:\n"
            << "   exposure_ms: " << r.camera.exposureMs << "\n"
            << "   gain_db: " << r.camera.gainDb << "\n"
            << "   responsivity: " << r.camera.responsivity << "\n"
            << "   electrons_per_dn: " << r.camera.electronsPerDn << "\n"
            << "   read_noise_dn: " << r.camera.readNoiseDn << "\n"
            << "   black_level_dn: " << r.camera.blackLevelDn << "\n"
            << "   defocus_sigma_px: " << r.camera.defocusSigmaPx << "\n"
            << "projector:\n"
            << "   gamma: " << r.projector.gamma << "\n"
            << "   black_level: " << r.projector.blackLevel << "\n"
            << "   brightness: " << r.projector.brightness << "\n"
            << "   falloff_reference_mm: " << r.projector.falloffReferenceMm << "\n"
            << "ambient: " << r.ambient << "\n"
            << "noise: " << (r.noise ? 1 : 0) << "\n"
            << "seed: " << r.seed << "\n";
        if (!out) throw SimError("rig file " + file + ": write failed");
    });
}

VirtualRig VirtualRig::load(const std::string& calibrationXml, const std::string& rigYml) {
    VirtualRig rig;
    std::error_code ec;
    if (!fs::is_regular_file(calibrationXml, ec))
        throw SimError("calibration file " + calibrationXml + ": not found");
    rig.calibration = CalibrationData::load(calibrationXml);
    rig.radiometry = loadRadiometry(rigYml);
    rig.validate("rig " + (rigYml.empty() ? calibrationXml : rigYml));
    return rig;
}

VirtualRig VirtualRig::load(const std::string& path) {
    std::error_code ec;
    if (fs::is_directory(path, ec)) {
        const fs::path d(path);
        std::string calib;
        for (const char* name : {"calibration.xml", "default_calibration.xml"})
            if (fs::is_regular_file(d / name, ec)) {
                calib = (d / name).string();
                break;
            }
        std::string yml;
        for (const char* name : {"rig.yml", "default_rig.yml"})
            if (fs::is_regular_file(d / name, ec)) {
                yml = (d / name).string();
                break;
            }
        if (!yml.empty()) return load(resolveCalibration(yml), yml);
        if (calib.empty())
            throw SimError("rig folder " + path + ": holds no calibration.xml and no rig.yml");
        return load(calib, "");
    }
    if (!fs::is_regular_file(path, ec)) throw SimError("rig file " + path + ": not found");
    const std::string ext = fs::path(path).extension().string();
    if (ext == ".xml") {
        // A plain calibration file: could still be a rig file in XML form; check for the key.
        cv::FileStorage fs;
        try {
            fs.open(path, cv::FileStorage::READ);
        } catch (const cv::Exception& e) {
            throw SimError("rig file " + path + ": cannot be parsed (" + e.err + ")");
        }
        if (fs.isOpened() && !fs["Kc"].empty()) return load(path, "");
    }
    return load(resolveCalibration(path), path);
}

VirtualRig VirtualRig::loadDefault() {
    return load(defaultRigFile());
}

void VirtualRig::save(const std::string& dir) const {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (!fs::is_directory(dir, ec)) throw SimError("rig folder " + dir + ": cannot be created");
    calibration.save((fs::path(dir) / "calibration.xml").string());
    saveRadiometry(radiometry, (fs::path(dir) / "rig.yml").string(), "calibration.xml");
}

void VirtualRig::validate(const std::string& what) const {
    const CalibrationData& c = calibration;
    if (c.frameWidth <= 0 || c.frameHeight <= 0 || c.frameWidth > 20000 || c.frameHeight > 20000)
        throw SimError(what + ": invalid camera frame size");
    if (c.screenResX <= 1 || c.screenResY <= 1 || c.screenResX > 20000 || c.screenResY > 20000)
        throw SimError(what + ": invalid projector screen size");
    auto checkK = [&](const cv::Matx33d& K, const char* name) {
        if (!(K(0, 0) > 0 && K(1, 1) > 0) || std::abs(K(2, 2) - 1.0) > 1e-9 || K(1, 0) != 0 ||
            K(2, 0) != 0 || K(2, 1) != 0)
            throw SimError(what + ": " + name + " is not a valid intrinsic matrix");
        for (int i = 0; i < 9; ++i)
            if (!std::isfinite(K.val[i])) throw SimError(what + ": " + name + " is not finite");
    };
    checkK(c.Kc, "Kc");
    checkK(c.Kp, "Kp");
    const cv::Matx33d RtR = c.Rp.t() * c.Rp;
    double dev = 0;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) dev = std::max(dev, std::abs(RtR(i, j) - (i == j ? 1.0 : 0.0)));
    if (dev > 1e-4 || cv::determinant(c.Rp) < 0)
        throw SimError(what + ": Rp is not a rotation matrix");
    for (int i = 0; i < 5; ++i)
        if (!std::isfinite(c.kc[i]) || !std::isfinite(c.kp[i]))
            throw SimError(what + ": non-finite distortion coefficient");
    if (cv::norm(c.Tp) <= 0) throw SimError(what + ": zero baseline (Tp = 0)");
}

cv::Vec3d VirtualRig::projectorCentre() const {
    // Rp comes from a float file and is orthonormal only to ~1e-7: use the true inverse so the
    // centre is exactly the point that projects to the projector's optical centre.
    return -(calibration.Rp.inv() * calibration.Tp);
}

}  // namespace sl::sim
