// The calibration dialog end to end, offline: import the six shipped sequences, calibrate in
// the worker thread while the GUI keeps processing events, check the result view and the list,
// save, and reconstruct skull_2x3 with the saved file.
#include <cmath>
#include <cstdlib>

#include <QApplication>
#include <QDir>
#include <QElapsedTimer>
#include <QListWidget>
#include <QSignalSpy>
#include <QTimer>
#include <QtTest>

#include "app/calibration_dialog.h"
#include "core/calibration/calibration_data.h"
#include "core/calibration/virtual_calibration.h"
#include "core/codec/codec.h"
#include "core/sim/virtual_stage.h"
#include "core/io/frame_sequence_io.h"
#include "core/triangulation/triangulator.h"
#include "support/test_support.h"

using sl::app::CalibrationDialog;

class TestCalibrationDialog : public QObject {
    Q_OBJECT
private slots:
    void initTestCase() {
        // A private settings store so that the test neither reads nor changes the user's.
        QCoreApplication::setOrganizationName("SLStudioTest");
        QCoreApplication::setApplicationName("test_app_calibration");
        QSettings::setDefaultFormat(QSettings::IniFormat);
        QSettings::setPath(QSettings::IniFormat, QSettings::UserScope,
                           QString::fromStdString(sl::test::makeTempDir("calib-dialog-settings")));
        QSettings s;
        s.setValue("camera/backend", "none");
        s.setValue("projector/backend", "none");
    }

    void offlineCalibrationEndToEnd() {
        if (!sl::test::haveExampleData()) {
            if (sl::test::inCi()) QFAIL("example data missing (CI=true)");
            QSKIP("example data not found; set SLSTUDIO_DATA");
        }
        CalibrationDialog dialog(nullptr);
        dialog.show();
        QVERIFY(QTest::qWaitForWindowExposed(&dialog));
        QVERIFY(!dialog.hasCamera());

        QCOMPARE(dialog.importSequences(QString::fromStdString(sl::test::examplePath("calibration"))), 6);
        QCOMPARE(dialog.sequenceCount(), 6);
        sl::TargetSpec t;
        t.type = sl::TargetType::Checkerboard;
        t.rows = 9;
        t.cols = 13;
        t.spacing = 10;
        dialog.setTarget(t);
        dialog.setScreenSize(1824, 1140);

        QSignalSpy finished(&dialog, &CalibrationDialog::calibrationFinished);
        // The GUI must keep processing events while the worker runs: count timer ticks.
        int ticks = 0;
        QTimer ticker;
        QObject::connect(&ticker, &QTimer::timeout, [&] { ++ticks; });
        ticker.start(20);
        QElapsedTimer clock;
        clock.start();
        QVERIFY(dialog.startCalibration());
        QVERIFY(dialog.isCalibrating());
        QVERIFY(!dialog.startCalibration());  // one at a time
        QVERIFY(finished.wait(240000));
        const double seconds = clock.elapsed() / 1000.0;
        QCOMPARE(finished.first().first().toBool(), true);
        // At least a tick per 100 ms on average while calibrating (a frozen GUI gives ~0).
        QVERIFY2(ticks > seconds * 10 * 0.5, qPrintable(QString("ticks %1 in %2 s").arg(ticks).arg(seconds)));

        auto res = dialog.result();
        QVERIFY(res != nullptr);
        QCOMPARE(res->usedViews(), 6);
        QVERIFY(res->data.cam_error <= 0.35);
        QVERIFY(res->data.proj_error <= 0.6);
        for (int i = 0; i < 6; ++i) {
            QVERIFY(dialog.itemChecked(i));
            QVERIFY2(dialog.itemText(i).contains("camera"), qPrintable(dialog.itemText(i)));
        }
        QVERIFY(dialog.reportText().contains("Views: 6 given, 6 used"));
        // The result view shows the selected sequence's residual image (colour, with arrows).
        auto* list = dialog.findChild<QListWidget*>("sequenceList");
        QVERIFY(list);
        list->setCurrentRow(2);
        QCoreApplication::processEvents();
        const QImage shown = dialog.viewImage();
        QCOMPARE(shown.size(), QSize(1688, 1352));
        int green = 0;
        for (int y = 0; y < shown.height(); y += 2)
            for (int x = 0; x < shown.width(); x += 2) {
                const QRgb p = shown.pixel(x, y);
                green += qGreen(p) > 200 && qRed(p) < 40 && qBlue(p) < 40;
            }
        QVERIFY2(green > 20, qPrintable(QString::number(green)));
        if (const char* shots = std::getenv("SL_SCREENSHOT_DIR"))
            dialog.grab().save(QDir(shots).filePath("calib-dialog.png"));

        // Save, and the triangulator uses the saved file.
        const QString path = QString::fromStdString(sl::test::makeTempDir("calib-dialog")) + "/calibration.xml";
        QSignalSpy saved(&dialog, &CalibrationDialog::calibrationSaved);
        QVERIFY(dialog.saveCalibration(path, true));
        QCOMPARE(saved.count(), 1);
        QCOMPARE(saved.first().first().toString(), QFileInfo(path).absoluteFilePath());
        const sl::CalibrationData cal = sl::CalibrationData::load(path.toStdString());
        const sl::FrameSequence frames = sl::readFrameSequence(sl::test::examplePath("skull_2x3"));
        auto dec = sl::CodecRegistry::instance().createDecoder(
            "PhaseShift2x3", {cal.screenResX, cal.screenResY, sl::CodecDir::Horizontal});
        const sl::PointCloud cloud = sl::Triangulator(cal).triangulate(dec->decode(frames));
        QVERIFY(cloud.countValid() > 200000);
        const cv::Vec3f p = cloud.xyz.at<cv::Vec3f>(500, 1300);
        QVERIFY(std::isfinite(p[2]));
        QVERIFY2(std::fabs(p[2] - 422.4f) < 5.f, qPrintable(QString::number(p[2])));

        // Export writes the seq_*/patternFrames_* layout, which imports again.
        const QString exp = QString::fromStdString(sl::test::makeTempDir("calib-dialog-export"));
        QVERIFY(dialog.exportSequences(exp));
        CalibrationDialog again(nullptr);
        QCOMPARE(again.importSequences(exp), 6);
    }

    // Snap through the device interfaces: the virtual camera and projector share a stage whose
    // scene holds the board at a new pose before each Snap.
    void snapWithVirtualDevices() {
        const std::string id = "calibration-dialog-test";
        {
            QSettings s;
            s.setValue("camera/backend", "virtual");
            s.setValue("camera/id", QString::fromStdString(id));
            s.setValue("projector/backend", "virtual");
            s.setValue("projector/id", QString::fromStdString(id));
            s.setValue("trigger/delay", 0);
        }
        const sl::sim::VirtualRig rig = sl::sim::VirtualRig::loadDefault();
        auto stage = sl::sim::VirtualStage::get(id);
        sl::TargetSpec t;
        t.rows = 9;
        t.cols = 13;
        t.spacing = 15;
        const auto poses = sl::virtualBoardPoses(rig, t, 4);
        CalibrationDialog dialog(nullptr);
        QVERIFY(dialog.hasCamera());
        dialog.setTarget(t);
        for (const auto& pose : poses) {
            sl::sim::Scene scene;
            scene.surfaces.push_back(sl::sim::makeCheckerboard(9, 13, 15, pose, 0.12, 0.6));
            stage->setScanner(std::make_shared<const sl::sim::VirtualScanner>(rig, std::move(scene)));
            QVERIFY(dialog.snap());
        }
        QCOMPARE(dialog.sequenceCount(), 4);
        QSignalSpy finished(&dialog, &CalibrationDialog::calibrationFinished);
        QVERIFY(dialog.startCalibration());
        QVERIFY(finished.wait(240000));
        QCOMPARE(finished.first().first().toBool(), true);
        auto res = dialog.result();
        QCOMPARE(res->usedViews(), 4);
        QCOMPARE(res->data.screenResX, rig.projectorSize().width);
        QVERIFY(std::fabs(res->data.Kc(0, 0) / rig.calibration.Kc(0, 0) - 1.0) < 0.02);
        QVERIFY(std::fabs(res->data.Kp(0, 0) / rig.calibration.Kp(0, 0) - 1.0) < 0.02);
        QSettings s;
        s.setValue("camera/backend", "none");
        s.setValue("projector/backend", "none");
    }

    void nothingToCalibrate() {
        CalibrationDialog dialog(nullptr);
        QVERIFY(!dialog.startCalibration());
        QVERIFY(!dialog.saveCalibration("/nonexistent/x.xml", true));
        QCOMPARE(dialog.importSequences("/nonexistent-folder-for-test"), 0);
    }
};

int main(int argc, char** argv) {
    if (!std::getenv("DISPLAY") && !std::getenv("QT_QPA_PLATFORM")) setenv("QT_QPA_PLATFORM", "offscreen", 1);
    QApplication app(argc, argv);
    TestCalibrationDialog t;
    return QTest::qExec(&t, argc, argv);
}

#include "test_calibration_dialog.moc"
