// SLStudio: the desktop application. With no configuration it scans the virtual scene with
// the virtual scanner; Scan > Start (or --start) shows live point clouds.
#include <QApplication>
#include <QCommandLineParser>
#include <QTimer>
#include <cstdio>

#include "app/cloud_view.h"
#include "app/main_window.h"
#include "core/util/log.h"
#include "core/util/memory.h"

int main(int argc, char** argv) {
    sl::keepFreedImageMemory();  // maps and clouds are reallocated for every scan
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
    const QCommandLineOption verbose("verbose", "Also print the log on standard error.");
    parser.addOption(start);
    parser.addOption(single);
    parser.addOption(verbose);
    parser.process(app);
    if (parser.isSet(verbose))
        sl::Logger::instance().addSink(
            [](const sl::LogRecord& r) { std::fprintf(stderr, "%s\n", r.format().c_str()); });

    sl::app::MainWindow window;
    window.show();
    if (parser.isSet(start))
        QTimer::singleShot(0, &window, [&window] { window.startScan(); });
    else if (parser.isSet(single))
        QTimer::singleShot(0, &window, [&window] { window.singleScan(); });
    return app.exec();
}
