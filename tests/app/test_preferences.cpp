// Preferences: defaults on a fresh install, every registered codec offered, values that
// persist across a restart of the main window through the one settings store, and stored
// values that are invalid falling back to the defaults with a log line.
#include <QApplication>
#include <QCheckBox>
#include <QComboBox>
#include <QMessageBox>
#include <QSpinBox>
#include <QTimer>
#include <QtTest>

#include "app/app_settings.h"
#include "app/main_window.h"
#include "app/panels.h"
#include "app/preferences_dialog.h"
#include "app_test_support.h"
#include "core/calibration/calibration_data.h"
#include "core/codec/codec.h"

using namespace sl;
using namespace sl::app;

class PreferencesTest : public QObject {
    Q_OBJECT

  private slots:
    void init() { apptest::clearSettings(); }

    void freshInstallUsesTheVirtualScanner() {
        MainWindow w;
        const AppSettings& s = w.settings();
        QCOMPARE(QString::fromStdString(s.codec), QString("PhaseShift2x3"));
        QVERIFY(s.direction == CodecDir::Horizontal);
        QCOMPARE(QString::fromStdString(s.cameraBackend), QString("virtual"));
        QCOMPARE(QString::fromStdString(s.projectorBackend), QString("virtual"));
        QVERIFY(s.triggerMode == TriggerMode::Software);
        QVERIFY(s.continuous);
        QVERIFY(!s.outputFolder.isEmpty());
        // The default calibration exists, so Start works without configuration.
        QVERIFY(QFileInfo::exists(QString::fromStdString(s.effectiveCalibrationPath())));
        w.logPanel()->flush();
        QVERIFY(!w.logPanel()->toPlainText().contains("invalid"));
    }

    void dialogListsEveryRegisteredCodec() {
        MainWindow w;
        std::unique_ptr<PreferencesDialog> dlg(w.createPreferencesDialog());
        auto* combo = dlg->findChild<QComboBox*>("codecCombo");
        QVERIFY(combo);
        QStringList listed;
        for (int i = 0; i < combo->count(); ++i) listed << combo->itemData(i).toString();
        QStringList registered;
        for (const std::string& n : CodecRegistry::instance().names(false))
            registered << QString::fromStdString(n);
        QCOMPARE(listed, registered);
        QVERIFY(!listed.contains("Calibration"));  // internal
        QCOMPARE(combo->currentData().toString(), QString("PhaseShift2x3"));
        const QString shots = qEnvironmentVariable("SLSTUDIO_SCREENSHOT_DIR");
        if (!shots.isEmpty()) {
            dlg->show();
            QVERIFY(QTest::qWaitForWindowExposed(dlg.get()));
            QVERIFY(dlg->grab().save(shots + "/app-preferences.png"));
        }
        auto* cameras = dlg->findChild<QComboBox*>("cameraDeviceCombo");
        QVERIFY(cameras->count() >= 1);
        QCOMPARE(cameras->currentData().toString(), QString("default"));
    }

    void valuesPersistAcrossRestart() {
        {
            MainWindow w;
            std::unique_ptr<PreferencesDialog> dlg(w.createPreferencesDialog());
            auto* combo = dlg->findChild<QComboBox*>("codecCombo");
            const int gray = combo->findData("GrayCode");
            QVERIFY(gray >= 0);
            combo->setCurrentIndex(gray);
            dlg->findChild<QSpinBox*>("delaySpin")->setValue(75);
            dlg->findChild<QCheckBox*>("verticalCheck")->setChecked(true);
            auto* kp = dlg->findChild<QCheckBox*>("projectorDistortionCheck");
            QVERIFY(kp);
            QVERIFY(kp->isChecked());  // on by default
            kp->setChecked(false);
            w.acceptPreferences(*dlg);
        }
        MainWindow restarted;
        QCOMPARE(QString::fromStdString(restarted.settings().codec), QString("GrayCode"));
        QCOMPARE(restarted.settings().triggerDelayMs, 75);
        QVERIFY(restarted.settings().direction == CodecDir::Both);
        QVERIFY(!restarted.settings().correctProjectorDistortion);
        std::unique_ptr<PreferencesDialog> dlg(restarted.createPreferencesDialog());
        QVERIFY(!dlg->findChild<QCheckBox*>("projectorDistortionCheck")->isChecked());
        QCOMPARE(dlg->findChild<QComboBox*>("codecCombo")->currentData().toString(),
                 QString("GrayCode"));
        QCOMPARE(dlg->findChild<QSpinBox*>("delaySpin")->value(), 75);
    }

    void exportAndLoadCalibration() {
        MainWindow w;
        const CalibrationData original =
            CalibrationData::load(w.settings().effectiveCalibrationPath());
        const QString dir = apptest::scratchDir();
        for (const char* ext : {"xml", "slcalib", "m"}) {
            const QString path = dir + "/exported." + ext;
            w.setPathHook([&](const QString&, const QString&, bool) { return path; });
            QVERIFY(w.exportCalibration());
            QVERIFY2(QFileInfo(path).size() > 100, ext);
        }
        // The exported XML reads back as the same rig, and loading it makes it the one in use.
        w.setPathHook([&](const QString&, const QString&, bool) { return dir + "/exported.xml"; });
        QVERIFY(w.loadCalibration());
        QCOMPARE(w.settings().calibrationPath, QFileInfo(dir + "/exported.xml").absoluteFilePath());
        const CalibrationData back = CalibrationData::load((dir + "/exported.xml").toStdString());
        QVERIFY(cv::norm(cv::Mat(back.Kc), cv::Mat(original.Kc)) < 1e-3);
        QVERIFY(cv::norm(cv::Mat(back.Tp), cv::Mat(original.Tp)) < 1e-3);
        QCOMPARE(back.frameSize(), original.frameSize());

        // A file that is not a calibration is refused with the file named, and the current
        // calibration stays.
        const QString bad = dir + "/not_a_calibration.xml";
        {
            QFile f(bad);
            QVERIFY(f.open(QIODevice::WriteOnly));
            f.write("<?xml version=\"1.0\"?><opencv_storage></opencv_storage>");
        }
        QTimer closer;  // accepts the warning box
        int boxes = 0;
        connect(&closer, &QTimer::timeout, [&] {
            for (QWidget* top : QApplication::topLevelWidgets())
                if (auto* box = qobject_cast<QMessageBox*>(top); box && box->isVisible()) {
                    ++boxes;
                    box->accept();
                }
        });
        closer.start(20);
        w.setPathHook([&](const QString&, const QString&, bool) { return bad; });
        QVERIFY(!w.loadCalibration());
        closer.stop();
        QCOMPARE(boxes, 1);
        QCOMPARE(w.settings().calibrationPath, QFileInfo(dir + "/exported.xml").absoluteFilePath());
        w.logPanel()->flush();
        QVERIFY(w.logPanel()->toPlainText().contains("not_a_calibration.xml"));
    }

    void corruptValuesFallBackWithALogLine() {
        {
            QSettings s;
            s.setValue("pattern/mode", "NoSuchCodec");
            s.setValue("trigger/delay", "soon");
            s.setValue("aquisition", "sometimes");
            s.sync();
        }
        MainWindow w;
        QCOMPARE(QString::fromStdString(w.settings().codec), QString("PhaseShift2x3"));
        QCOMPARE(w.settings().triggerDelayMs, AppSettings().triggerDelayMs);
        QVERIFY(w.settings().continuous);
        w.logPanel()->flush();
        const QString log = w.logPanel()->toPlainText();
        QVERIFY2(log.contains("pattern/mode = 'NoSuchCodec' is invalid"), qPrintable(log));
        QVERIFY(log.contains("using the default 'PhaseShift2x3'"));
        QVERIFY(log.contains("trigger/delay = 'soon'"));
        QVERIFY(log.contains("aquisition = 'sometimes'"));
        // Saving writes the repaired values back.
        w.applySettings(w.settings());
        QSettings s;
        QCOMPARE(s.value("pattern/mode").toString(), QString("PhaseShift2x3"));
    }
};

SLAPP_TEST_MAIN(PreferencesTest, "slapp-preferences")
#include "test_preferences.moc"
