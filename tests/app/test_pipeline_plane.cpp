// The scan pipeline (scan, decode and triangulation threads with their mailboxes) on a
// minimal analytic rig registered by this test: a camera that sees whatever the projector
// shows on a fronto-parallel plane at a known depth. The clouds must lie on that plane;
// single-shot mode must drain itself; reconstruct() must give the same plane.
#include <QAction>
#include <QApplication>
#include <QtTest>
#include <cmath>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "app/app_settings.h"
#include "app/main_window.h"
#include "app/pipeline.h"
#include "app_test_support.h"
#include "core/calibration/calibration_data.h"
#include "devices/camera.h"
#include "devices/projector.h"

using namespace sl;
using namespace sl::app;

namespace {

constexpr double kPlaneZ = 500.0;  // mm
const cv::Size kCamera(320, 240);
const cv::Size kScreen(400, 300);

CalibrationData planeRig() {
    CalibrationData c;
    c.Kc = cv::Matx33d(400, 0, 160, 0, 400, 120, 0, 0, 1);
    c.Kp = cv::Matx33d(500, 0, 200, 0, 500, 150, 0, 0, 1);
    c.Rp = cv::Matx33d::eye();
    c.Tp = cv::Vec3d(-80, 0, 0);  // projector 80 mm to the right of the camera
    c.frameWidth = kCamera.width;
    c.frameHeight = kCamera.height;
    c.screenResX = kScreen.width;
    c.screenResY = kScreen.height;
    return c;
}

// What the projector currently shows, shared with the camera.
struct Screen {
    std::mutex mutex;
    std::vector<cv::Mat> patterns;
    cv::Mat shown;
};
Screen& screen() {
    static Screen s;
    return s;
}

class PlaneProjector : public Projector {
  public:
    explicit PlaneProjector(bool needsUpload = false) : needsUpload_(needsUpload) {}
    bool requiresPatternUpload() const override { return needsUpload_; }
    ProjectorInfo info() const override { return {"testplane", "0", "Test plane projector"}; }
    cv::Size screenSize() const override { return kScreen; }
    void setPatterns(const std::vector<cv::Mat>& p) override {
        std::lock_guard<std::mutex> lock(screen().mutex);
        screen().patterns = p;
    }
    void displayPattern(int i) override {
        std::lock_guard<std::mutex> lock(screen().mutex);
        if (i < 0 || i >= int(screen().patterns.size()))
            throw DeviceError("test projector: pattern " + std::to_string(i) +
                              " was never uploaded");
        screen().shown = screen().patterns[i];
    }
    void displayBlack() override { displayImage(cv::Mat(kScreen, CV_8UC1, cv::Scalar(0))); }
    void displayWhite() override { displayImage(cv::Mat(kScreen, CV_8UC1, cv::Scalar(255))); }
    void displayImage(const cv::Mat& image) override {
        std::lock_guard<std::mutex> lock(screen().mutex);
        screen().shown = image;
    }

  private:
    bool needsUpload_;
};

class PlaneCamera : public Camera {
  public:
    PlaneCamera() {
        // Where each camera pixel's ray meets the plane, in projector pattern pixels.
        const CalibrationData c = planeRig();
        mapX_.create(kCamera);
        mapY_.create(kCamera);
        for (int y = 0; y < kCamera.height; ++y)
            for (int x = 0; x < kCamera.width; ++x) {
                const double X = (x - c.Kc(0, 2)) / c.Kc(0, 0) * kPlaneZ + c.Tp[0];
                const double Y = (y - c.Kc(1, 2)) / c.Kc(1, 1) * kPlaneZ + c.Tp[1];
                mapX_(y, x) = float(c.Kp(0, 0) * X / kPlaneZ + c.Kp(0, 2));
                mapY_(y, x) = float(c.Kp(1, 1) * Y / kPlaneZ + c.Kp(1, 2));
            }
    }
    CameraInfo info() const override { return {"testplane", "0", "Test", "plane camera"}; }
    void startCapture() override { capturing_ = true; }
    void stopCapture() override { capturing_ = false; }
    bool isCapturing() const override { return capturing_; }
    TriggerMode triggerMode() const override { return mode_; }
    void setTriggerMode(TriggerMode m) override { mode_ = m; }
    CameraSettings settings() const override { return settings_; }
    void setSettings(const CameraSettings& s) override { settings_ = s; }
    cv::Size frameSize() const override { return kCamera; }
    std::optional<CameraFrame> getFrame(std::chrono::milliseconds) override {
        cv::Mat shown;
        {
            std::lock_guard<std::mutex> lock(screen().mutex);
            shown = screen().shown;
        }
        if (shown.empty()) return std::nullopt;
        std::this_thread::sleep_for(std::chrono::milliseconds(3));  // an exposure
        cv::Mat image, lit;
        // The pixel centre convention: pattern pixel c covers [c-0.5, c+0.5].
        cv::remap(shown, image, mapX_, mapY_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
        image.convertTo(lit, CV_8U, 0.8, 20);
        return CameraFrame{lit, 0.0, 0};
    }

  private:
    cv::Mat1f mapX_, mapY_;
    bool capturing_ = false;
    TriggerMode mode_ = TriggerMode::Software;
    CameraSettings settings_;
};

SL_REGISTER_CAMERA_BACKEND(
    "testplane", "analytic plane (tests)",
    [] {
        return std::vector<CameraInfo>{{"testplane", "0", "Test", "plane camera"}};
    },
    [](const std::string&, TriggerMode) -> std::unique_ptr<Camera> {
        return std::make_unique<PlaneCamera>();
    });
SL_REGISTER_PROJECTOR_BACKEND(
    "testplane", "analytic plane (tests)",
    [] {
        return std::vector<ProjectorInfo>{{"testplane", "0", "Test plane projector"}};
    },
    [](const std::string&) -> std::unique_ptr<Projector> {
        return std::make_unique<PlaneProjector>();
    });
// The same projector, but its patterns must be uploaded beforehand (like a flashed DLP).
SL_REGISTER_PROJECTOR_BACKEND(
    "testflash", "analytic plane, patterns flashed (tests)",
    [] {
        return std::vector<ProjectorInfo>{{"testflash", "0", "Test flashed projector"}};
    },
    [](const std::string&) -> std::unique_ptr<Projector> {
        return std::make_unique<PlaneProjector>(true);
    });

// Median and share of finite points within `tol` mm of the plane.
void planeStats(const PointCloud& cloud, double* median, double* within, int* valid, double tol) {
    std::vector<float> z;
    for (int y = 0; y < cloud.xyz.rows; ++y)
        for (int x = 0; x < cloud.xyz.cols; ++x) {
            const cv::Vec3f p = cloud.xyz.at<cv::Vec3f>(y, x);
            if (std::isfinite(p[2])) z.push_back(p[2]);
        }
    *valid = int(z.size());
    if (z.empty()) return;
    std::nth_element(z.begin(), z.begin() + z.size() / 2, z.end());
    *median = z[z.size() / 2];
    size_t ok = 0;
    for (float v : z) ok += std::abs(v - kPlaneZ) <= tol ? 1 : 0;
    *within = double(ok) / z.size();
}

}  // namespace

class PipelinePlaneTest : public QObject {
    Q_OBJECT
    AppSettings settings_;
    QString calibrationPath_;

  private slots:
    void initTestCase() {
        calibrationPath_ = apptest::scratchDir() + "/plane_calibration.xml";
        planeRig().save(calibrationPath_.toStdString());
        settings_.cameraBackend = "testplane";
        settings_.cameraId = "0";
        settings_.projectorBackend = "testplane";
        settings_.projectorId = "0";
        settings_.calibrationPath = calibrationPath_;
        settings_.codec = "PhaseShift2x3";
    }

    void continuousCloudsLieOnThePlane() {
        Pipeline pipeline;
        pipeline.setDisplayLimit(0);
        std::vector<CloudPtr> clouds;
        connect(&pipeline, &Pipeline::cloudReady, this, [&] {
            if (CloudPtr c = pipeline.takeCloud()) clouds.push_back(c);
        });
        QString error;
        QVERIFY2(pipeline.start(settings_, &error), qPrintable(error));
        QCOMPARE(pipeline.runningThreads(), 3);
        QVERIFY(apptest::waitFor([&] { return clouds.size() >= 3; }, 20000));
        pipeline.stop();
        QCOMPARE(pipeline.runningThreads(), 0);
        QVERIFY(!pipeline.isActive());

        // The projector covers the right ~3/4 of the view at this depth.
        for (const CloudPtr& c : clouds) {
            double median = 0, within = 0;
            int valid = 0;
            planeStats(c->cloud, &median, &within, &valid, 1.0);
            QVERIFY2(valid > kCamera.area() / 2, qPrintable(QString::number(valid)));
            QVERIFY2(std::abs(median - kPlaneZ) < 0.5, qPrintable(QString::number(median)));
            QVERIFY2(within > 0.95, qPrintable(QString::number(within)));
            QCOMPARE(c->display->validPoints, valid);
            QVERIFY(c->times.captureMs > 0);
            QVERIFY(c->times.decodeMs > 0);
            QVERIFY(c->times.triangulateMs > 0);
        }
        // Sequences are numbered in order; the mailbox may skip some but never reorders.
        for (size_t i = 1; i < clouds.size(); ++i)
            QVERIFY(clouds[i]->sequence > clouds[i - 1]->sequence);
    }

    void singleShotDrainsAndStops() {
        Pipeline pipeline;
        AppSettings s = settings_;
        s.continuous = false;
        int clouds = 0, stopped = 0;
        connect(&pipeline, &Pipeline::cloudReady, this,
                [&] { clouds += pipeline.takeCloud() ? 1 : 0; });
        connect(&pipeline, &Pipeline::stopped, this, [&] { ++stopped; });
        QVERIFY(pipeline.start(s));
        QVERIFY(apptest::waitFor([&] { return stopped == 1; }, 20000));
        QVERIFY(apptest::waitFor([&] { return clouds == 1; }, 2000));
        QCOMPARE(pipeline.runningThreads(), 0);
        QVERIFY(pipeline.latestSequence() != nullptr);
        QCOMPARE(int(pipeline.latestSequence()->frames.size()), 6);

        // The captured sequence reconstructs to the same plane offline.
        Pipeline offline;
        CloudPtr cloud;
        connect(&offline, &Pipeline::cloudReady, this, [&] { cloud = offline.takeCloud(); });
        QString error;
        QVERIFY2(
            offline.reconstruct(pipeline.latestSequence()->frames, settings_, QString(), &error),
            qPrintable(error));
        QVERIFY(apptest::waitFor([&] { return cloud != nullptr && !offline.isActive(); }, 20000));
        double median = 0, within = 0;
        int valid = 0;
        planeStats(cloud->cloud, &median, &within, &valid, 1.0);
        QVERIFY(std::abs(median - kPlaneZ) < 0.5);

        // A sequence of the wrong length is refused with a message, not decoded.
        FrameSequence shortSeq(pipeline.latestSequence()->frames.begin(),
                               pipeline.latestSequence()->frames.begin() + 3);
        QVERIFY(!offline.reconstruct(shortSeq, settings_, QString(), &error));
        QVERIFY2(error.contains("needs 6"), qPrintable(error));
        QCOMPARE(offline.runningThreads(), 0);
    }

    void slowConsumerNeverQueues() {
        // The GUI side takes nothing for a while: only the newest cloud waits, older ones
        // are replaced, and memory stays bounded.
        Pipeline pipeline;
        QVERIFY(pipeline.start(settings_));
        QTest::qWait(1500);
        pipeline.stop();
        CloudPtr first = pipeline.takeCloud();
        QVERIFY(first != nullptr);
        QVERIFY(first->sequence >= 3);
        QVERIFY(pipeline.takeCloud() == nullptr);
    }

    void patternUploadForProjectorsThatNeedIt() {
        {
            std::lock_guard<std::mutex> lock(screen().mutex);
            screen().patterns.clear();
        }
        apptest::clearSettings();
        MainWindow w;
        AppSettings s = settings_;
        s.projectorBackend = "testflash";
        w.applySettings(s);
        QAction* upload = w.action("actionUploadScanPatterns");
        QVERIFY(!upload->isEnabled());  // not known to need it yet

        // The scan does not upload to such a projector: with nothing flashed it fails
        // cleanly, and the window now offers the upload.
        int failures = 0;
        connect(w.pipeline(), &Pipeline::failed, this, [&] { ++failures; });
        w.startScan();
        QVERIFY(apptest::waitFor([&] { return !w.pipeline()->isActive(); }, 10000));
        QCOMPARE(failures, 1);
        QCOMPARE(w.pipeline()->runningThreads(), 0);
        QVERIFY(upload->isEnabled());
        QVERIFY(w.action("actionUploadCalibrationPatterns")->isEnabled());

        upload->trigger();  // runs in the background
        QVERIFY(apptest::waitFor([&] { return upload->isEnabled(); }, 10000));
        {
            std::lock_guard<std::mutex> lock(screen().mutex);
            QCOMPARE(int(screen().patterns.size()), 6);  // PhaseShift2x3, horizontal
        }
        const long before = w.cloudsReceived();
        w.startScan();
        QVERIFY(apptest::waitForClouds(w, before, 1, 20000));
        w.stopScan();
        double median = 0, within = 0;
        int valid = 0;
        planeStats(w.lastCloud()->cloud, &median, &within, &valid, 1.0);
        QVERIFY(std::abs(median - kPlaneZ) < 0.5);

        // A projector that needs no upload keeps the actions disabled.
        s.projectorBackend = "testplane";
        w.applySettings(s);
        w.startScan();
        QVERIFY(apptest::waitForClouds(w, w.cloudsReceived(), 1, 20000));
        w.stopScan();
        QVERIFY(!upload->isEnabled());
    }

    void badCalibrationIsReported() {
        Pipeline pipeline;
        AppSettings s = settings_;
        s.calibrationPath = apptest::scratchDir() + "/missing.xml";
        QString error;
        QVERIFY(!pipeline.start(s, &error));
        QVERIFY2(error.contains("missing.xml"), qPrintable(error));
        QCOMPARE(pipeline.runningThreads(), 0);
        QVERIFY(!pipeline.isActive());
    }
};

SLAPP_TEST_MAIN(PipelinePlaneTest, "slapp-pipeline-plane")
#include "test_pipeline_plane.moc"
