// SLStudio: the desktop application. With no configuration it scans the virtual scene with
// the virtual scanner; Scan > Start (or --start) shows live point clouds.
#include <QApplication>
#include <QCommandLineParser>
#include <QTimer>

#include "app/cloud_view.h"
#include "app/main_window.h"

int main(int argc, char** argv) {
    sl::app::configureSurfaceFormat();  // before the QApplication (VTK's OpenGL needs)
    QApplication app(argc, argv);
    QApplication::setOrganizationName("SLStudio");
    QApplication::setApplicationName("SLStudio");
    QApplication::setApplicationVersion(SLSTUDIO_VERSION);

    QCommandLineParser parser;
    parser.setApplicationDescription("SLStudio: real-time structured-light 3-D scanning");
    parser.addHelpOption();
    parser.addVersionOption();
    const QCommandLineOption start("start", "Start scanning as soon as the window is shown.");
    const QCommandLineOption single("single", "Take one scan as soon as the window is shown.");
    parser.addOption(start);
    parser.addOption(single);
    parser.process(app);

    sl::app::MainWindow window;
    window.show();
    if (parser.isSet(start))
        QTimer::singleShot(0, &window, [&window] { window.startScan(); });
    else if (parser.isSet(single))
        QTimer::singleShot(0, &window, [&window] { window.singleScan(); });
    return app.exec();
}
