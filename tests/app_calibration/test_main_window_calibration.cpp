// Calibration from the main window: the "Perform calibration" action opens the dialog, and a
// calibration the dialog saves becomes the one the scan pipeline triangulates with.
#include <QApplication>
#include <QtTest>

#include <QAction>

#include "app/calibration_dialog.h"
#include "app/main_window.h"
#include "app/pipeline.h"
#include "app_test_support.h"
#include "core/calibration/calibration_data.h"
#include "core/sim/rig.h"

using namespace sl;
using namespace sl::app;

class MainWindowCalibrationTest : public QObject {
    Q_OBJECT
private slots:
    void actionOpensDialogAndSavedFileIsUsed() {
        apptest::clearSettings();
        MainWindow window;
        window.show();
        QVERIFY(QTest::qWaitForWindowExposed(&window));
        QAction* a = window.action("actionPerformCalibration");
        QVERIFY(a && a->isEnabled());
        a->trigger();
        CalibrationDialog* dialog = nullptr;
        QVERIFY(apptest::waitFor([&] { return (dialog = window.findChild<CalibrationDialog*>()) != nullptr; }, 5000));
        QVERIFY(dialog->isVisible());
        QVERIFY(dialog->hasCamera());  // the default virtual camera

        // What the dialog's Save writes: here the virtual rig's geometry with a changed focal
        // length, so that its use is visible.
        CalibrationData cal = sim::VirtualRig::loadDefault().calibration;
        cal.Kc(0, 0) = cal.Kc(1, 1) = 1811.5;
        const QString path = apptest::scratchDir() + "/saved_calibration.xml";
        cal.save(path.toStdString());
        emit dialog->calibrationSaved(path);
        QCOMPARE(window.settings().calibrationPath, path);
        dialog->close();

        window.action("actionStart")->trigger();
        QVERIFY(window.pipeline()->isActive());
        QCOMPARE(window.pipeline()->calibration().Kc(0, 0), 1811.5);
        window.action("actionStop")->trigger();
        QVERIFY(apptest::waitFor([&] { return !window.pipeline()->isActive(); }, 10000));
    }
};

SLAPP_TEST_MAIN(MainWindowCalibrationTest, "test_app_calibration_main_window")

#include "test_main_window_calibration.moc"
