#include "core/calibration/virtual_calibration.h"

#include <cmath>
#include <filesystem>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/persistence.hpp>

#include "core/error.h"
#include "core/io/frame_sequence_io.h"
#include "core/sim/virtual_scanner.h"

namespace sl {

namespace {

cv::Matx33d rot(const cv::Vec3d& axisAngleDeg) {
    cv::Matx33d R;
    cv::Rodrigues(cv::Vec3d(axisAngleDeg * (CV_PI / 180.0)), R);
    return R;
}

// The point where the camera axis passes closest to the projector axis (camera frame).
cv::Vec3d convergencePoint(const sim::VirtualRig& rig) {
    const cv::Vec3d cp = rig.projectorCentre();
    const cv::Vec3d dp = rig.calibration.Rp.t() * cv::Vec3d(0, 0, 1);
    const cv::Vec3d dc(0, 0, 1);
    // Minimise |s dc - (cp + u dp)|.
    const double a = dc.dot(dc), b = dc.dot(dp), c = dp.dot(dp), d = dc.dot(cp), e = dp.dot(cp);
    const double den = a * c - b * b;
    double s = den > 1e-9 ? (d * c - b * e) / den : 500.0;
    if (!(s > 50)) s = 500.0;
    return {0, 0, s};
}

// Board extent (board frame) including the border the renderer draws.
std::vector<cv::Vec3d> outline(const TargetSpec& t) {
    const double s = t.spacing, m = t.type == TargetType::Checkerboard ? 2 * s : s;
    const double x1 = (t.cols - 1) * s + m, y1 = (t.rows - 1) * s + m;
    return {{-m, -m, 0}, {x1, -m, 0}, {x1, y1, 0}, {-m, y1, 0}};
}

bool visible(const sim::VirtualRig& rig, const TargetSpec& t, const sim::Pose& p) {
    const auto& c = rig.calibration;
    const double margin = 8;
    for (const auto& b : outline(t)) {
        const cv::Vec3d X = p.R * b + p.t;
        cv::Point2d q;
        if (!sim::projectPoint(c.Kc, c.kc, X, q)) return false;
        if (q.x < margin || q.y < margin || q.x > c.frameWidth - margin || q.y > c.frameHeight - margin)
            return false;
        if (!sim::projectPoint(c.Kp, c.kp, c.Rp * X + c.Tp, q)) return false;
        if (q.x < margin || q.y < margin || q.x > c.screenResX - margin || q.y > c.screenResY - margin)
            return false;
    }
    // Facing the camera and the projector (normal +z points away from both).
    const cv::Vec3d n = p.R * cv::Vec3d(0, 0, 1);
    const cv::Vec3d centre = p.R * cv::Vec3d((t.cols - 1) * t.spacing / 2, (t.rows - 1) * t.spacing / 2, 0) + p.t;
    const cv::Vec3d toProj = rig.projectorCentre() - centre;
    return n.dot(-centre) < -0.4 * cv::norm(centre) && n.dot(toProj) < -0.4 * cv::norm(toProj);
}

}  // namespace

std::vector<sim::Pose> virtualBoardPoses(const sim::VirtualRig& rig, const TargetSpec& target,
                                         int count) {
    // Tilt about x, tilt about y, in-plane roll (deg), depth offset (fraction of the distance).
    static const double table[][4] = {
        {0, 0, 0, 0},        {24, 0, 6, -0.08},    {-24, 0, -6, 0.08},  {0, 24, 10, 0},
        {0, -24, -10, -0.05}, {17, 17, -14, 0.1},  {-17, 17, 14, -0.1}, {17, -17, 18, 0.05},
        {-17, -17, -18, -0.04}, {28, -8, 0, 0.14}, {-8, 28, 8, -0.12},  {8, -28, -8, 0.03},
    };
    const int n = int(sizeof table / sizeof table[0]);
    const cv::Vec3d centre = convergencePoint(rig);
    const cv::Vec3d half((target.cols - 1) * target.spacing / 2, (target.rows - 1) * target.spacing / 2, 0);
    std::vector<sim::Pose> poses;
    for (int k = 0; k < count; ++k) {
        const double* row = table[k % n];
        // Later rounds vary the lateral position and scale the tilts a little.
        const int round = k / n;
        const double f = 1.0 - 0.15 * round;
        const cv::Vec3d lateral(18.0 * std::cos(1.7 * k), 14.0 * std::sin(2.3 * k), 0);
        sim::Pose p;
        for (double shrink = 1.0; shrink > 0.1; shrink *= 0.8) {
            const cv::Matx33d R = rot({0, 0, row[2] * f}) * rot({0, row[1] * f * shrink, 0}) *
                                  rot({row[0] * f * shrink, 0, 0});
            const cv::Vec3d c = centre * (1.0 + row[3] * shrink) + lateral * shrink;
            p.R = R;
            p.t = c - R * half;
            if (visible(rig, target, p)) break;
        }
        poses.push_back(p);
    }
    return poses;
}

VirtualCalibrationSet renderVirtualCalibrationSet(const sim::VirtualRig& rig,
                                                  const VirtualCalibrationOptions& o) {
    o.target.validate();
    if (o.target.type == TargetType::AsymmetricCircles)
        throw CalibrationError("virtual calibration: asymmetric circle grids are not rendered "
                               "(use checkerboard or circles)");
    if (o.poses < 3) throw CalibrationError("virtual calibration: need at least 3 poses");
    VirtualCalibrationSet set;
    set.truth = rig.calibration;
    set.target = o.target;
    set.poses = virtualBoardPoses(rig, o.target, o.poses);
    const auto& t = o.target;
    const cv::Vec3d centre = convergencePoint(rig);
    for (size_t k = 0; k < set.poses.size(); ++k) {
        sim::Scene scene;
        if (t.type == TargetType::Checkerboard)
            scene.surfaces.push_back(
                sim::makeCheckerboard(t.rows, t.cols, t.spacing, set.poses[k], o.dark, o.light));
        else
            scene.surfaces.push_back(sim::makeCircleGrid(
                t.rows, t.cols, t.spacing, o.circleDiameter > 0 ? o.circleDiameter : 0.5 * t.spacing,
                set.poses[k], o.light, o.dark));
        if (o.background) {
            sim::Pose wall;
            wall.t = cv::Vec3d(0, 0, centre[2] * 1.5);
            scene.surfaces.push_back(sim::Surface::plane(wall, 0, 0, sim::Albedo::uniform(0.25)));
        }
        sim::VirtualScanner scanner(rig, std::move(scene));
        scanner.setSeed(o.seed + 1000 * k);
        set.sequences.push_back(scanner.renderSequence("Calibration", CodecDir::Both));
        set.names.push_back("calseq" + std::to_string(k + 1));
    }
    return set;
}

void VirtualCalibrationSet::save(const std::string& dir) const {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw FrameError("cannot create '" + dir + "': " + ec.message());
    for (size_t k = 0; k < sequences.size(); ++k)
        writeFrameSequence(dir + "/" + names[k], sequences[k], "frameSeq_", ".png");
    truth.save(dir + "/true_calibration.xml");
    const std::string posesPath = dir + "/poses.yml";
    cv::FileStorage fs(posesPath, cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
    if (!fs.isOpened()) throw CalibrationError("cannot write '" + posesPath + "'");
    fs << "target" << toString(target.type) << "rows" << target.rows << "cols" << target.cols
       << "spacing" << target.spacing;
    fs << "poses" << "[";
    for (size_t k = 0; k < poses.size(); ++k) {
        cv::Vec3d r;
        cv::Rodrigues(cv::Mat(poses[k].R), r);
        fs << "{" << "name" << names[k] << "rvec" << cv::Mat(r) << "t" << cv::Mat(poses[k].t) << "}";
    }
    fs << "]";
}

}  // namespace sl
