// The main window on the default virtual scanner, driven through its actions as a user
// would: Start shows live clouds of the virtual scene, Stop joins every worker thread,
// Save point cloud writes PLY and PCD that PCL reads back identical to the last cloud,
// hammering Start/Stop neither crashes nor leaks threads, and the view is not blank.
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <QAction>
#include <QApplication>
#include <QDialog>
#include <QDir>
#include <QLabel>
#include <QtTest>
#include <algorithm>
#include <cmath>
#include <random>

#include "app/calibration_dialog.h"
#include "app/cloud_view.h"
#include "app/main_window.h"
#include "app/panels.h"
#include "app/pipeline.h"
#include "app_test_support.h"
#include "core/sim/virtual_scanner.h"

using namespace sl;
using namespace sl::app;

namespace {

// Depth range (mm) of what the default virtual camera sees, from the simulator's ground truth.
struct SceneTruth {
    float zMin = 0, zMax = 0;
    int visible = 0;  // pixels that see a lit surface
};

const SceneTruth& sceneTruth() {
    static const SceneTruth truth = [] {
        SceneTruth t;
        const sim::VirtualScanner scanner = sim::VirtualScanner::loadDefault();
        const sim::GroundTruth& gt = scanner.groundTruth();
        t.zMin = std::numeric_limits<float>::max();
        t.zMax = std::numeric_limits<float>::lowest();
        for (int y = 0; y < gt.depth.rows; ++y)
            for (int x = 0; x < gt.depth.cols; ++x) {
                const float z = gt.depth.at<float>(y, x);
                if (!std::isfinite(z)) continue;
                t.zMin = std::min(t.zMin, z);
                t.zMax = std::max(t.zMax, z);
            }
        t.visible = cv::countNonZero(gt.mask);
        return t;
    }();
    return truth;
}

int finitePoints(const PointCloud& c) {
    int n = 0;
    for (int y = 0; y < c.xyz.rows; ++y)
        for (int x = 0; x < c.xyz.cols; ++x)
            n += std::isfinite(c.xyz.at<cv::Vec3f>(y, x)[2]) ? 1 : 0;
    return n;
}

}  // namespace

class MainWindowTest : public QObject {
    Q_OBJECT
    std::unique_ptr<MainWindow> window_;
    int baselineThreads_ = 0;

    void trigger(const char* name) {
        QAction* a = window_->action(name);
        QVERIFY2(a, name);
        QVERIFY2(a->isEnabled(), name);
        a->trigger();
    }

  private slots:
    void initTestCase() {
        apptest::clearSettings();  // a fresh install: every default
        window_ = std::make_unique<MainWindow>();
        window_->resize(1200, 800);
        window_->show();
        QVERIFY(QTest::qWaitForWindowExposed(window_.get()));
        QCOMPARE(QString::fromStdString(window_->settings().cameraBackend), QString("virtual"));
        QCOMPARE(QString::fromStdString(window_->settings().projectorBackend), QString("virtual"));
        sceneTruth();
    }

    void startShowsCloudsOfTheVirtualScene() {
        std::vector<CloudPtr> clouds;
        auto conn = connect(window_.get(), &MainWindow::cloudReceived, this,
                            [&] { clouds.push_back(window_->lastCloud()); });
        trigger("actionStart");
        QVERIFY(window_->pipeline()->isActive());
        QCOMPARE(window_->pipeline()->runningThreads(), 3);
        QVERIFY(apptest::waitFor([&] { return window_->pipeline()->workerThreadIds().size() == 3; },
                                 2000));
        const std::vector<long> workers = window_->pipeline()->workerThreadIds();
        QCOMPARE(apptest::aliveThreads(workers), 3);
        QVERIFY(!window_->action("actionStart")->isEnabled());
        QVERIFY(window_->action("actionStop")->isEnabled());
        QVERIFY2(apptest::waitFor([&] { return clouds.size() >= 3; }, 60000),
                 qPrintable(QString("clouds: %1").arg(clouds.size())));
        disconnect(conn);

        const SceneTruth& truth = sceneTruth();
        const cv::Size camera = window_->pipeline()->calibration().frameSize();
        for (const CloudPtr& c : clouds) {
            QCOMPARE(c->cloud.size(), camera);
            const int valid = finitePoints(c->cloud);
            // Most lit pixels decode; none can appear where the camera sees no lit surface
            // (2 % slack for edge pixels the decoder's mask and the ground truth disagree on).
            QVERIFY2(valid > truth.visible / 2, qPrintable(QString::number(valid)));
            QVERIFY2(valid <= truth.visible * 1.02, qPrintable(QString::number(valid)));
            QCOMPARE(c->display->validPoints, valid);
            // The view draws a decimated copy within the pipeline's limit.
            QVERIFY(int(c->display->size()) <= window_->pipeline()->displayLimit());
            QVERIFY(c->display->size() > 0);
            int inside = 0;
            for (int y = 0; y < c->cloud.xyz.rows; ++y)
                for (int x = 0; x < c->cloud.xyz.cols; ++x) {
                    const float z = c->cloud.xyz.at<cv::Vec3f>(y, x)[2];
                    if (std::isfinite(z) && z >= truth.zMin - 5 && z <= truth.zMax + 5) ++inside;
                }
            QVERIFY2(inside >= 0.99 * valid, qPrintable(QString("%1 of %2 points in %3..%4 mm")
                                                            .arg(inside)
                                                            .arg(valid)
                                                            .arg(truth.zMin)
                                                            .arg(truth.zMax)));
            QVERIFY(c->times.captureMs > 0 && c->times.decodeMs > 0 && c->times.triangulateMs > 0);
        }
        QVERIFY(window_->cloudRate() > 0);
        QVERIFY(window_->findChild<QLabel*>("rateLabel")->text().startsWith("PCPS: "));
        QVERIFY(window_->findChild<QLabel*>("timesLabel")->text().contains("triangulate"));

        trigger("actionStop");
        QVERIFY(!window_->pipeline()->isActive());
        QCOMPARE(window_->pipeline()->runningThreads(), 0);
        QVERIFY(window_->action("actionStart")->isEnabled());
        // The three worker threads are gone from the process. Others (OpenCV's pool, the
        // GL driver's) are created once on first use: what is left now is the baseline.
        QVERIFY(apptest::waitFor([&] { return apptest::aliveThreads(workers) == 0; }, 1000));
        QTest::qWait(200);
        baselineThreads_ = apptest::processThreads();

        // Panels were fed.
        QVERIFY(!window_->findChild<ImagePanel*>("upPanel")->image().isNull());
        QVERIFY(!window_->findChild<ImagePanel*>("shadingPanel")->image().isNull());
        QVERIFY(!window_->findChild<ImagePanel*>("framesPanel")->image().isNull());
        window_->logPanel()->flush();
        QVERIFY(window_->logPanel()->toPlainText().contains("triangulate"));
    }

    void savePointCloudAsPlyAndPcd() {
        CloudPtr last = window_->lastCloud();
        QVERIFY(last);
        const PointCloud& cloud = last->cloud;
        const QString ply = apptest::scratchDir() + "/saved.ply";
        const QString pcd = apptest::scratchDir() + "/saved.pcd";

        window_->setPathHook([&](const QString&, const QString& filters, bool folder) {
            return (!folder && filters.contains("PLY")) ? ply : QString();
        });
        trigger("actionSavePointCloud");
        window_->setPathHook([&](const QString&, const QString&, bool) { return pcd; });
        trigger("actionSavePointCloud");
        window_->setPathHook({});

        pcl::PointCloud<pcl::PointXYZRGB> fromPly, fromPcd;
        QCOMPARE(pcl::io::loadPLYFile(ply.toStdString(), fromPly), 0);
        QCOMPARE(pcl::io::loadPCDFile(pcd.toStdString(), fromPcd), 0);

        // PLY: the finite points in row-major order. PCD: the organised grid with NaNs.
        QCOMPARE(int(fromPly.size()), finitePoints(cloud));
        QCOMPARE(int(fromPcd.width), cloud.xyz.cols);
        QCOMPARE(int(fromPcd.height), cloud.xyz.rows);
        size_t k = 0;
        for (int y = 0; y < cloud.xyz.rows; ++y)
            for (int x = 0; x < cloud.xyz.cols; ++x) {
                const cv::Vec3f p = cloud.xyz.at<cv::Vec3f>(y, x);
                const pcl::PointXYZRGB& q = fromPcd.at(x, y);
                if (!std::isfinite(p[2])) {
                    QVERIFY(!std::isfinite(q.z));
                    continue;
                }
                const pcl::PointXYZRGB& r = fromPly[k++];
                for (const pcl::PointXYZRGB* s : {&q, &r}) {
                    if (std::abs(s->x - p[0]) > 1e-4f || std::abs(s->y - p[1]) > 1e-4f ||
                        std::abs(s->z - p[2]) > 1e-4f)
                        QFAIL(qPrintable(QString("point (%1,%2) differs").arg(x).arg(y)));
                    if (s->r != cloud.shading.at<uchar>(y, x)) QFAIL("colour differs");
                }
            }
        QCOMPARE(k, fromPly.size());
    }

    void saveFramesAndReconstructFromFolder() {
        FramePtr frames = window_->pipeline()->latestSequence();
        QVERIFY(frames);
        const QString dir = apptest::scratchDir() + "/sequence";
        window_->setPathHook(
            [&](const QString&, const QString&, bool folder) { return folder ? dir : QString(); });
        trigger("actionSaveFrameSequence");
        QCOMPARE(QDir(dir).entryList({"frameSeq_*.bmp"}, QDir::Files).size(),
                 int(frames->frames.size()));

        const long before = window_->cloudsReceived();
        const int validBefore = window_->lastCloud()->display->validPoints;
        trigger("actionReconstructFolder");
        window_->setPathHook({});
        QVERIFY(apptest::waitForClouds(*window_, before, 1, 30000));
        QVERIFY(apptest::waitFor([&] { return !window_->pipeline()->isActive(); }, 5000));
        QCOMPARE(window_->pipeline()->runningThreads(), 0);
        // The same scene from a saved sequence: about as many points as live (noise differs).
        const int valid = window_->lastCloud()->display->validPoints;
        QVERIFY2(std::abs(valid - validBefore) < 0.03 * validBefore,
                 qPrintable(QString("%1 vs %2").arg(valid).arg(validBefore)));
    }

    void hammeringStartStopNeitherCrashesNorLeaks() {
        std::mt19937 rng(7);
        std::uniform_int_distribution<int> pause(0, 60);
        for (int i = 0; i < 20; ++i) {
            window_->startScan();
            QVERIFY(window_->pipeline()->isActive());
            QTest::qWait(pause(rng));
            window_->stopScan();
            QVERIFY(!window_->pipeline()->isActive());
            QCOMPARE(window_->pipeline()->runningThreads(), 0);
            // QThread::wait() returns as the thread function ends; the kernel thread is
            // gone a moment later.
            const std::vector<long> tids = window_->pipeline()->workerThreadIds();
            QVERIFY(apptest::waitFor([&] { return apptest::aliveThreads(tids) == 0; }, 1000));
        }
        QVERIFY2(
            apptest::waitFor([&] { return apptest::processThreads() <= baselineThreads_; }, 3000),
            qPrintable(QString("threads %1, baseline %2")
                           .arg(apptest::processThreads())
                           .arg(baselineThreads_)));
        // Still working afterwards.
        const long before = window_->cloudsReceived();
        window_->startScan();
        QVERIFY(apptest::waitForClouds(*window_, before, 2, 60000));
        window_->stopScan();
        QCOMPARE(window_->pipeline()->runningThreads(), 0);
    }

    void overExposureTurnsTheHistogramWarningOn() {
        HistogramPanel* histogram = window_->histogramPanel();
        QVERIFY(!histogram->warningShown());  // the default exposure does not saturate
        AppSettings s = window_->settings();
        const AppSettings saved = s;
        s.shutterMs = 20 * s.shutterMs;  // 20x the light: most lit pixels clip at 255
        window_->applySettings(s);
        const long before = window_->cloudsReceived();
        window_->startScan();
        QVERIFY(apptest::waitForClouds(*window_, before, 1, 30000));
        QVERIFY(apptest::waitFor([&] { return histogram->warningShown(); }, 5000));
        window_->stopScan();
        window_->applySettings(saved);
        // Back to normal exposure: the warning goes away again.
        const long again = window_->cloudsReceived();
        window_->startScan();
        QVERIFY(apptest::waitForClouds(*window_, again, 1, 30000));
        QVERIFY(apptest::waitFor([&] { return !histogram->warningShown(); }, 5000));
        window_->stopScan();
    }

    void screenshotShowsTheCloud() {
        QVERIFY(window_->lastCloud());
        QTest::qWait(300);
        const QImage view = window_->cloudView()->grabImage();
        QVERIFY(!view.isNull());
        QVERIFY(view.width() > 200 && view.height() > 200);
        // Lit pixels in the middle half of the view, where the cloud is after the initial fit.
        int lit = 0, total = 0;
        for (int y = view.height() / 4; y < 3 * view.height() / 4; y += 2)
            for (int x = view.width() / 4; x < 3 * view.width() / 4; x += 2) {
                ++total;
                lit += qGray(view.pixel(x, y)) > 30 ? 1 : 0;
            }
        QVERIFY2(lit > total / 5, qPrintable(QString("%1 of %2 lit").arg(lit).arg(total)));

        // Colour by depth paints the points with the colour map (shading is grey).
        auto colourful = [](const QImage& img) {
            int n = 0;
            for (int y = 0; y < img.height(); y += 3)
                for (int x = 0; x < img.width(); x += 3) {
                    const QRgb p = img.pixel(x, y);
                    n += std::abs(qRed(p) - qBlue(p)) > 60 ? 1 : 0;
                }
            return n;
        };
        const int greyColourful = colourful(view);
        trigger("actionColorDepth");
        QTest::qWait(100);
        const int depthColourful = colourful(window_->cloudView()->grabImage());
        const QString shots = qEnvironmentVariable("SLSTUDIO_SCREENSHOT_DIR");
        if (!shots.isEmpty()) QVERIFY(window_->grab().save(shots + "/app-depth.png"));
        trigger("actionColorShading");
        QVERIFY2(depthColourful > 10 * (greyColourful + 100),
                 qPrintable(QString("%1 vs %2").arg(depthColourful).arg(greyColourful)));

        // The action writes the same view as PNG.
        const QString png = apptest::scratchDir() + "/shot.png";
        window_->setPathHook([&](const QString&, const QString&, bool) { return png; });
        trigger("actionSaveScreenshot");
        window_->setPathHook({});
        QImage saved(png);
        QCOMPARE(saved.size(), view.size());

        // For the documentation: the whole window.
        if (!shots.isEmpty()) QVERIFY(window_->grab().save(shots + "/app-main.png"));
    }

    void performCalibrationOpensTheDialog() {
        trigger("actionPerformCalibration");
        QDialog* dialog = nullptr;
        QVERIFY(apptest::waitFor(
            [&] {
                for (QDialog* d : window_->findChildren<QDialog*>())
                    if (qobject_cast<CalibrationDialog*>(d) && d->isVisible()) dialog = d;
                return dialog != nullptr;
            },
            5000));
        dialog->close();
    }

    void cleanupTestCase() { window_.reset(); }
};

SLAPP_TEST_MAIN(MainWindowTest, "slapp-main-window")
#include "test_main_window.moc"
