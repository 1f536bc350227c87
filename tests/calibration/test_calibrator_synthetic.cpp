// The calibrator on analytic decoded maps (pinhole camera and projector, a checkerboard plane
// at known poses): exact recovery without noise, and automatic rejection of a view whose
// projector coordinates are corrupted.
#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/calibration/calibrator.h"
#include "core/error.h"

namespace sl {
namespace {

const cv::Size kCam(640, 480), kProj(800, 600);
const cv::Matx33d kKc(700, 0, 319.5, 0, 700, 239.5, 0, 0, 1);
const cv::Matx33d kKp(900, 0, 399.5, 0, 900, 420, 0, 0, 1);

struct Rig {
    cv::Matx33d R;
    cv::Vec3d T;
};

Rig rig() {
    Rig r;
    cv::Rodrigues(cv::Vec3d(0.02, -0.25, 0.01), r.R);
    r.T = {120, -5, 20};
    return r;
}

// Decoded maps of a 6x8 (inner corners) checkerboard with 12 mm squares at pose (R, t).
DecodedMaps render(const cv::Matx33d& R, const cv::Vec3d& t) {
    const Rig g = rig();
    DecodedMaps m;
    m.up.create(kCam, CV_32F);
    m.vp.create(kCam, CV_32F);
    m.mask = cv::Mat::zeros(kCam, CV_8U);
    cv::Mat albedo(kCam, CV_32F, cv::Scalar(0));
    const cv::Vec3d n = R * cv::Vec3d(0, 0, 1);
    const cv::Matx33d Ki = kKc.inv();
    for (int y = 0; y < kCam.height; ++y)
        for (int x = 0; x < kCam.width; ++x) {
            const cv::Vec3d d = Ki * cv::Vec3d(x, y, 1);
            const double s = n.dot(t) / n.dot(d);
            const cv::Vec3d X = s * d;
            const cv::Vec3d b = R.t() * (X - t);  // board coordinates
            const double s12 = 12.0;
            if (b[0] < -2 * s12 || b[1] < -2 * s12 || b[0] > 9 * s12 || b[1] > 7 * s12) continue;
            // Albedo averaged over 4x4 sub-pixel samples (an anti-aliased image of the board).
            float acc = 0;
            for (int sy = 0; sy < 4; ++sy)
                for (int sx = 0; sx < 4; ++sx) {
                    const cv::Vec3d ds = Ki * cv::Vec3d(x - 0.375 + 0.25 * sx, y - 0.375 + 0.25 * sy, 1);
                    const cv::Vec3d bs = R.t() * (n.dot(t) / n.dot(ds) * ds - t);
                    const bool in = bs[0] >= -s12 && bs[1] >= -s12 && bs[0] <= 8 * s12 && bs[1] <= 6 * s12;
                    const int i = int(std::floor(bs[0] / s12)), j = int(std::floor(bs[1] / s12));
                    acc += in && ((i + j) & 1) ? 0.2f : 0.9f;
                }
            albedo.at<float>(y, x) = acc / 16;
            const cv::Vec3d P = g.R * X + g.T;
            const cv::Vec3d q = kKp * P;
            m.up.at<float>(y, x) = float(q[0] / q[2]);
            m.vp.at<float>(y, x) = float(q[1] / q[2]);
            m.mask.at<uchar>(y, x) = 255;
        }
    // Decoding noise of 0.05 projector px (noise-free maps make every robust fit degenerate).
    // The seed through int64_t: the pose offset can be negative, and converting a negative double
    // straight to an unsigned type is undefined.
    cv::RNG rng(uint64_t(int64_t(1000 * t[0] + t[1])) + 17);
    cv::Mat noise(kCam, CV_32F);
    rng.fill(noise, cv::RNG::NORMAL, 0, 0.05);
    m.up += noise;
    rng.fill(noise, cv::RNG::NORMAL, 0, 0.05);
    m.vp += noise;
    albedo.convertTo(m.shading, CV_8U, 250);
    return m;
}

std::vector<std::pair<cv::Matx33d, cv::Vec3d>> poses() {
    std::vector<std::pair<cv::Matx33d, cv::Vec3d>> p;
    const double a[][3] = {{0.1, 0.3, 0.05}, {-0.35, 0.1, -0.1}, {0.3, -0.3, 0.2}, {-0.2, -0.35, -0.15}, {0.35, 0.2, 0.0}};
    for (const auto& r : a) {
        cv::Matx33d R;
        cv::Rodrigues(cv::Vec3d(r[0], r[1], r[2]), R);
        const cv::Vec3d c(0, 0, 420);
        p.push_back({R, c - R * cv::Vec3d(42, 30, 0)});
    }
    return p;
}

CalibratorOptions options() {
    CalibratorOptions o;
    o.target.rows = 6;
    o.target.cols = 8;
    o.target.spacing = 12;
    o.screenSize = kProj;
    // The analytic rig has no distortion and its projector principal point off centre.
    o.flags.camera = parseCalibrationFlags("fix_aspect_ratio,fix_principal_point,fix_k1,fix_k2,fix_k3,zero_tangent_dist");
    o.flags.projector = parseCalibrationFlags("fix_aspect_ratio,fix_k1,fix_k2,fix_k3,zero_tangent_dist");
    return o;
}

TEST(CalibratorSynthetic, RecoversAnalyticRigAndRejectsCorruptedView) {
    Calibrator c(options());
    const auto ps = poses();
    for (size_t k = 0; k < ps.size(); ++k) {
        DecodedMaps m = render(ps[k].first, ps[k].second);
        if (k == 3) {
            // A decoding failure: vp bent by several projector pixels (locally smooth, so each
            // corner still maps, but no pose explains the view).
            for (int y = 0; y < m.vp.rows; ++y)
                for (int x = 0; x < m.vp.cols; ++x) m.vp.at<float>(y, x) += float(4e-4 * (x - 320.0) * (x - 320.0));
        }
        c.addDecoded(m, "view" + std::to_string(k));
    }
    const CalibrationResult r = c.calibrate();
    EXPECT_EQ(r.usedViews(), 4) << r.report();
    EXPECT_EQ(r.views[3].status, ViewStatus::Rejected) << r.views[3].message;
    ASSERT_FALSE(r.notes.empty());
    EXPECT_NE(r.notes[0].find("view3"), std::string::npos) << r.notes[0];
    EXPECT_NE(r.report().find("rejected"), std::string::npos);
    EXPECT_GT(r.views[3].projectorError, 3 * r.data.proj_error);  // reported with its pose fit

    const Rig g = rig();
    EXPECT_NEAR(r.data.Kc(0, 0), kKc(0, 0), 0.005 * kKc(0, 0));
    EXPECT_NEAR(r.data.Kp(0, 0), kKp(0, 0), 0.005 * kKp(0, 0));
    EXPECT_NEAR(r.data.Kp(0, 2), kKp(0, 2), 3.0);
    EXPECT_NEAR(r.data.Kp(1, 2), kKp(1, 2), 3.0);
    cv::Vec3d dr;
    cv::Rodrigues(cv::Mat(r.data.Rp * g.R.t()), dr);
    EXPECT_LT(cv::norm(dr) * 180 / CV_PI, 0.3);
    EXPECT_LT(cv::norm(r.data.Tp - g.T), 2.5);  // mm, of a 122 mm baseline
    EXPECT_LT(r.data.cam_error, 0.15);
    EXPECT_LT(r.data.proj_error, 0.2);

    // Without rejection the corrupted view stays and the projector error grows.
    CalibratorOptions keep = options();
    keep.rejectOutliers = false;
    Calibrator c2(keep);
    for (size_t k = 0; k < ps.size(); ++k) {
        DecodedMaps m = render(ps[k].first, ps[k].second);
        if (k == 3)
            for (int y = 0; y < m.vp.rows; ++y)
                for (int x = 0; x < m.vp.cols; ++x) m.vp.at<float>(y, x) += float(4e-4 * (x - 320.0) * (x - 320.0));
        c2.addDecoded(m, "view" + std::to_string(k));
    }
    const CalibrationResult r2 = c2.calibrate();
    EXPECT_EQ(r2.usedViews(), 5);
    EXPECT_GT(r2.data.proj_error, 2 * r.data.proj_error);
}

// Other stereo flags are accepted: refining the intrinsics in the stereo step keeps the rig.
TEST(CalibratorSynthetic, StereoWithIntrinsicRefinement) {
    CalibratorOptions o = options();
    o.flags.stereo = parseCalibrationFlags("use_intrinsic_guess,fix_aspect_ratio,fix_k1,fix_k2,fix_k3,zero_tangent_dist");
    Calibrator c(o);
    const auto ps = poses();
    for (size_t k = 0; k < ps.size(); ++k) c.addDecoded(render(ps[k].first, ps[k].second), "v" + std::to_string(k));
    const CalibrationResult r = c.calibrate();
    EXPECT_EQ(r.usedViews(), 5);
    const Rig g = rig();
    cv::Vec3d dr;
    cv::Rodrigues(cv::Mat(r.data.Rp * g.R.t()), dr);
    EXPECT_LT(cv::norm(dr) * 180 / CV_PI, 0.3);
    EXPECT_LT(cv::norm(r.data.Tp - g.T), 2.5);
    EXPECT_NEAR(r.data.Kp(0, 0), kKp(0, 0), 0.005 * kKp(0, 0));
    EXPECT_NE(r.report().find("use_intrinsic_guess"), std::string::npos);
}

TEST(CalibratorSynthetic, TooFewViewsNamesTheFailures) {
    Calibrator c(options());
    const auto ps = poses();
    c.addDecoded(render(ps[0].first, ps[0].second), "good");
    DecodedMaps blank = render(ps[1].first, ps[1].second);
    blank.shading.setTo(128);
    c.addDecoded(blank, "blank");
    c.addSequence(FrameSequence(11, cv::Mat(kCam, CV_8U, cv::Scalar(0))), "short");
    try {
        c.calibrate();
        FAIL() << "expected CalibrationError";
    } catch (const CalibrationError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("at least 3"), std::string::npos) << m;
        EXPECT_NE(m.find("blank"), std::string::npos) << m;
        EXPECT_NE(m.find("short: unreadable - 11 frames"), std::string::npos) << m;
    }
    EXPECT_THROW(parseCalibrationFlags("fix_everything"), CalibrationError);
    EXPECT_EQ(parseCalibrationFlags("CALIB_FIX_K3, zero_tangent_dist"), cv::CALIB_FIX_K3 | cv::CALIB_ZERO_TANGENT_DIST);
}

}  // namespace
}  // namespace sl
