// SLStudio: the desktop application. With no configuration it scans the virtual scene with
// the virtual scanner; Scan > Start shows live point clouds.
#include <QApplication>

#include "app/cloud_view.h"
#include "app/main_window.h"

int main(int argc, char** argv) {
    sl::app::configureSurfaceFormat();  // before the QApplication (VTK's OpenGL needs)
    QApplication app(argc, argv);
    QApplication::setOrganizationName("SLStudio");
    QApplication::setApplicationName("SLStudio");
    QApplication::setApplicationVersion(SLSTUDIO_VERSION);

    sl::app::MainWindow window;
    window.show();
    return app.exec();
}
