// The six shipped calibration sequences (checkerboard 9x13 inner corners, 10 mm, LC4500 pattern
// space 1824x1140), calibrated once per test run together with deliberately broken views: a
// sequence with 11 frames, one with a corrupt frame and one where no board is visible. The
// broken views must fail with a clear message while the six real ones calibrate to the
// accuracy of the shipped calibration.xml.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/calibration/calibrator.h"
#include "core/codec/codec.h"
#include "core/io/frame_sequence_io.h"
#include "core/triangulation/triangulator.h"
#include "support/test_support.h"

namespace fs = std::filesystem;

namespace sl {
namespace {

const cv::Size kScreen(1824, 1140);

std::string calseq(int i) { return test::examplePath("calibration/calseq" + std::to_string(i)); }

CalibratorOptions realOptions() {
    CalibratorOptions o;
    o.target.type = TargetType::Checkerboard;
    o.target.rows = 9;
    o.target.cols = 13;
    o.target.spacing = 10.0;
    o.screenSize = kScreen;
    return o;
}

double rotationAngleDeg(const cv::Matx33d& a, const cv::Matx33d& b) {
    cv::Vec3d r;
    cv::Rodrigues(cv::Mat(a * b.t()), r);
    return cv::norm(r) * 180.0 / CV_PI;
}

class RealCalibration : public ::testing::Test {
public:
    static void SetUpTestSuite() {
        if (!test::haveExampleData()) return;
        shipped_ = new CalibrationData(CalibrationData::load(test::examplePath("calibration/calibration.xml")));
        const std::string tmp = test::makeTempDir("calib-bad");
        // 11 frames: the last frame of calseq3 missing.
        const FrameSequence s3 = readFrameSequence(calseq(3));
        writeFrameSequence(tmp + "/eleven", FrameSequence(s3.begin(), s3.begin() + 11), "frameSeq_", ".png");
        // A corrupt frame: frame 5 of calseq4 truncated to a few bytes.
        writeFrameSequence(tmp + "/corrupt", readFrameSequence(calseq(4)), "frameSeq_", ".png");
        {
            std::ofstream f(tmp + "/corrupt/frameSeq_05.png", std::ios::binary | std::ios::trunc);
            f << "\x89PNG\r\n garbage";
        }
        // No board: the Calibration patterns seen on a plain wall.
        auto enc = CodecRegistry::instance().createEncoder("Calibration", {kScreen.width, kScreen.height, CodecDir::Both});
        FrameSequence wall;
        for (int k = 0; k < enc->numPatterns(); ++k) {
            cv::Mat f;
            cv::resize(enc->fullPattern(k), f, cv::Size(1688, 1352), 0, 0, cv::INTER_LINEAR);
            wall.push_back(f * 0.6);
        }

        calibrator_ = new Calibrator(realOptions());
        for (int i = 1; i <= 6; ++i) calibrator_->addSequenceFolder(calseq(i));
        calibrator_->addSequenceFolder(tmp + "/eleven");
        calibrator_->addSequenceFolder(tmp + "/corrupt");
        calibrator_->addSequence(wall, "wall");
        result_ = new CalibrationResult(calibrator_->calibrate());
    }
    static void TearDownTestSuite() {
        delete result_;
        delete calibrator_;
        delete shipped_;
        result_ = nullptr;
        calibrator_ = nullptr;
        shipped_ = nullptr;
    }
    void SetUp() override {
        SL_REQUIRE_EXAMPLE_DATA();
        ASSERT_NE(result_, nullptr);
    }
    static const CalibrationView& view(const std::string& name) {
        for (const auto& v : result_->views)
            if (v.name == name) return v;
        throw std::runtime_error("no view " + name);
    }

    static CalibrationData* shipped_;
    static Calibrator* calibrator_;
    static CalibrationResult* result_;
};
CalibrationData* RealCalibration::shipped_ = nullptr;
Calibrator* RealCalibration::calibrator_ = nullptr;
CalibrationResult* RealCalibration::result_ = nullptr;

void checkEveryVisibleBoardIsDetectedAndUsed() {
    using R = RealCalibration;
    for (int i = 1; i <= 6; ++i) {
        const auto& v = R::view("calseq" + std::to_string(i));
        EXPECT_EQ(v.status, ViewStatus::Used) << v.name << ": " << v.message;
        EXPECT_EQ(v.detection.imagePoints.size(), 117u) << v.name;
        EXPECT_GE(v.mappedPoints, 110) << v.name;
    }
    EXPECT_EQ(R::result_->usedViews(), 6);
}

void checkErrorsWithinBounds() {
    using R = RealCalibration;
    const auto& d = R::result_->data;
    EXPECT_LE(d.cam_error, 0.35);
    EXPECT_LE(d.proj_error, 0.6);
    EXPECT_LE(d.stereo_error, 0.6);
    for (const auto& v : R::result_->views)
        if (v.status == ViewStatus::Used) {
            EXPECT_GT(v.cameraError, 0.0);
            EXPECT_LT(v.cameraError, 0.6) << v.name;
            EXPECT_LT(v.projectorError, 1.0) << v.name;
        }
}

void checkAgreesWithShippedCalibration() {
    using R = RealCalibration;
    const auto& d = R::result_->data;
    const auto& s = *R::shipped_;
    EXPECT_NEAR(d.Kc(0, 0) / s.Kc(0, 0), 1.0, 0.015);
    EXPECT_NEAR(d.Kc(1, 1) / s.Kc(1, 1), 1.0, 0.015);
    EXPECT_NEAR(d.Kp(0, 0) / s.Kp(0, 0), 1.0, 0.015);
    EXPECT_NEAR(d.Kp(1, 1) / s.Kp(1, 1), 1.0, 0.015);
    EXPECT_LT(rotationAngleDeg(d.Rp, s.Rp), 0.5);
    EXPECT_NEAR(cv::norm(d.Tp) / cv::norm(s.Tp), 1.0, 0.03);
    EXPECT_EQ(d.frameWidth, 1688);
    EXPECT_EQ(d.frameHeight, 1352);
    EXPECT_EQ(d.screenResX, 1824);
    EXPECT_EQ(d.screenResY, 1140);
    // Spec §3.4 defaults: camera principal point fixed at the centre, no tangential terms.
    EXPECT_DOUBLE_EQ(d.Kc(0, 2), (1688 - 1) / 2.0);
    EXPECT_DOUBLE_EQ(d.Kc(1, 2), (1352 - 1) / 2.0);
    EXPECT_EQ(d.kc[2], 0.0);
    EXPECT_EQ(d.kc[1], 0.0);
}

void checkBrokenViewsFailWithClearMessages() {
    using R = RealCalibration;
    const auto& eleven = R::view("eleven");
    EXPECT_EQ(eleven.status, ViewStatus::Unreadable);
    EXPECT_NE(eleven.message.find("11 frames"), std::string::npos) << eleven.message;
    EXPECT_NE(eleven.message.find("12"), std::string::npos) << eleven.message;

    const auto& corrupt = R::view("corrupt");
    EXPECT_EQ(corrupt.status, ViewStatus::Unreadable);
    EXPECT_NE(corrupt.message.find("frameSeq_05.png"), std::string::npos) << corrupt.message;

    const auto& wall = R::view("wall");
    EXPECT_EQ(wall.status, ViewStatus::TargetNotFound);
    EXPECT_NE(wall.message.find("9x13"), std::string::npos) << wall.message;

    const std::string report = R::result_->report();
    for (const char* s : {"eleven", "corrupt", "wall", "11 frames", "frameSeq_05.png"})
        EXPECT_NE(report.find(s), std::string::npos) << s;
}

void checkStandardDeviationsAreSmallAndPositive() {
    using R = RealCalibration;
    ASSERT_GE(R::result_->cameraStdDev.size(), 5u);
    ASSERT_GE(R::result_->projectorStdDev.size(), 5u);
    EXPECT_GT(R::result_->cameraStdDev[1], 0.0);
    EXPECT_LT(R::result_->cameraStdDev[1], 0.01 * R::result_->data.Kc(1, 1));
    EXPECT_GT(R::result_->projectorStdDev[2], 0.0);  // projector principal point is free
    for (int k = 0; k < 3; ++k) {
        EXPECT_GT(R::result_->translationStdDev[k], 0.0);
        EXPECT_LT(R::result_->translationStdDev[k], 2.0);  // mm
        EXPECT_GT(R::result_->rotationStdDev[k], 0.0);
        EXPECT_LT(R::result_->rotationStdDev[k], 0.01);  // rad
    }
}

void checkSaveLoadAndExports() {
    using R = RealCalibration;
    const std::string dir = test::makeTempDir("calib-save");
    const std::string xml = dir + "/calibration.xml";
    R::result_->data.save(xml);
    const CalibrationData back = CalibrationData::load(xml);
    EXPECT_NEAR(back.Kc(0, 0), R::result_->data.Kc(0, 0), 1e-3);
    EXPECT_NEAR(back.Tp[0], R::result_->data.Tp[0], 1e-3);
    EXPECT_EQ(back.screenResX, 1824);
    EXPECT_FALSE(back.calibrationDate.empty());
    // Standard deviations are stored as extra keys.
    cv::FileStorage f(xml, cv::FileStorage::READ);
    cv::Mat camStd;
    f["cam_std"] >> camStd;
    ASSERT_FALSE(camStd.empty());
    EXPECT_NEAR(camStd.at<double>(1), R::result_->cameraStdDev[1], 1e-9);
    R::result_->data.exportAs(dir + "/cal.slcalib");
    R::result_->data.exportAs(dir + "/cal.m");
    EXPECT_GT(fs::file_size(dir + "/cal.slcalib"), 100u);
    EXPECT_GT(fs::file_size(dir + "/cal.m"), 100u);
}

void checkSkullReconstructionMatchesShippedCalibration() {
    using R = RealCalibration;
    const FrameSequence frames = readFrameSequence(test::examplePath("skull_2x3"));
    auto dec = CodecRegistry::instance().createDecoder("PhaseShift2x3", {1824, 1140, CodecDir::Horizontal});
    const DecodedMaps maps = dec->decode(frames);
    const PointCloud a = Triangulator(*R::shipped_).triangulate(maps);
    const PointCloud b = Triangulator(R::result_->data).triangulate(maps);
    std::vector<float> dist;
    for (int y = 0; y < a.xyz.rows; y += 2) {
        const auto* pa = a.xyz.ptr<cv::Vec3f>(y);
        const auto* pb = b.xyz.ptr<cv::Vec3f>(y);
        for (int x = 0; x < a.xyz.cols; x += 2)
            if (std::isfinite(pa[x][2]) && std::isfinite(pb[x][2]))
                dist.push_back(float(cv::norm(pa[x] - pb[x])));
    }
    ASSERT_GT(dist.size(), 50000u);
    std::nth_element(dist.begin(), dist.begin() + dist.size() / 2, dist.end());
    EXPECT_LE(dist[dist.size() / 2], 1.0f) << "median distance mm";
}

void checkResidualImagesShowEveryDetectedView() {
    using R = RealCalibration;
    for (size_t i = 0; i < R::result_->views.size(); ++i) {
        const cv::Mat img = R::result_->residualImage(i);
        if (R::result_->views[i].status == ViewStatus::Used) {
            ASSERT_EQ(img.type(), CV_8UC3);
            EXPECT_EQ(img.size(), cv::Size(1688, 1352));
            // Green (camera) arrows are drawn: some pixels are pure-ish green.
            cv::Mat green;
            cv::inRange(img, cv::Scalar(0, 200, 0), cv::Scalar(40, 255, 40), green);
            EXPECT_GT(cv::countNonZero(green), 100) << R::result_->views[i].name;
        }
    }
    EXPECT_TRUE(R::result_->residualImage(6).empty());  // "eleven": nothing to show
}

// Rows and cols given the other way round describe the same board turned by 90°: the explicit
// ordering pairs every corner with its own object point, so the calibration is the same
// (guards against spec §7.1 item 3, the swapped object-point ordering).
void checkRowsAndColsSwappedGiveTheSameCalibration() {
    using R = RealCalibration;
    CalibratorOptions o = realOptions();
    std::swap(o.target.rows, o.target.cols);
    Calibrator c(o);
    for (int i = 1; i <= 6; ++i) c.addSequenceFolder(calseq(i));
    const CalibrationResult r = c.calibrate();
    EXPECT_EQ(r.usedViews(), 6);
    EXPECT_NEAR(r.data.Kc(0, 0) / R::result_->data.Kc(0, 0), 1.0, 2e-3);
    EXPECT_NEAR(r.data.Kp(0, 0) / R::result_->data.Kp(0, 0), 1.0, 2e-3);
    EXPECT_NEAR(r.data.Kp(0, 2), R::result_->data.Kp(0, 2), 2.0);
    EXPECT_LT(rotationAngleDeg(r.data.Rp, R::result_->data.Rp), 0.05);
    EXPECT_NEAR(r.data.cam_error, R::result_->data.cam_error, 0.01);
}

// One test case runs every check on the shared calibration: test runners that start a process
// per test case (ctest) would otherwise calibrate the six views once per check.
TEST_F(RealCalibration, ShippedSequences) {
    {
        SCOPED_TRACE("EveryVisibleBoardIsDetectedAndUsed");
        checkEveryVisibleBoardIsDetectedAndUsed();
    }
    {
        SCOPED_TRACE("ErrorsWithinBounds");
        checkErrorsWithinBounds();
    }
    {
        SCOPED_TRACE("AgreesWithShippedCalibration");
        checkAgreesWithShippedCalibration();
    }
    {
        SCOPED_TRACE("BrokenViewsFailWithClearMessages");
        checkBrokenViewsFailWithClearMessages();
    }
    {
        SCOPED_TRACE("StandardDeviationsAreSmallAndPositive");
        checkStandardDeviationsAreSmallAndPositive();
    }
    {
        SCOPED_TRACE("SaveLoadAndExports");
        checkSaveLoadAndExports();
    }
    {
        SCOPED_TRACE("SkullReconstructionMatchesShippedCalibration");
        checkSkullReconstructionMatchesShippedCalibration();
    }
    {
        SCOPED_TRACE("ResidualImagesShowEveryDetectedView");
        checkResidualImagesShowEveryDetectedView();
    }
    {
        SCOPED_TRACE("RowsAndColsSwappedGiveTheSameCalibration");
        checkRowsAndColsSwappedGiveTheSameCalibration();
    }
}

}  // namespace
}  // namespace sl
