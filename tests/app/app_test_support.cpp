#include "app_test_support.h"

#include <QCoreApplication>
#include <QDir>
#include <QElapsedTimer>
#include <QFileInfo>
#include <QSettings>
#include <QTemporaryDir>
#include <QThread>
#include <cstdlib>
#include <fstream>
#include <string>

#include "app/cloud_view.h"
#include "app/main_window.h"

namespace sl::apptest {

namespace {
QString& scratch() {
    static QString dir;
    return dir;
}
}  // namespace

void prepareEnvironment(const char* suiteName) {
    static QTemporaryDir tmp(QDir::tempPath() + "/" + suiteName + "-XXXXXX");
    scratch() = tmp.path();
    QDir(tmp.path()).mkpath("config");
    QDir(tmp.path()).mkpath("runtime");
    QFile::setPermissions(tmp.path() + "/runtime",
                          QFileDevice::ReadOwner | QFileDevice::WriteOwner | QFileDevice::ExeOwner);
    setenv("XDG_CONFIG_HOME", (tmp.path() + "/config").toLocal8Bit().constData(), 1);
    setenv("XDG_RUNTIME_DIR", (tmp.path() + "/runtime").toLocal8Bit().constData(), 1);
    if (!std::getenv("QT_QPA_PLATFORM")) setenv("QT_QPA_PLATFORM", "xcb", 1);
    sl::app::configureSurfaceFormat();
}

QString scratchDir() {
    return scratch();
}

int processThreads() {
    std::ifstream status("/proc/self/status");
    std::string line;
    while (std::getline(status, line))
        if (line.rfind("Threads:", 0) == 0) return std::stoi(line.substr(8));
    return -1;
}

int aliveThreads(const std::vector<long>& tids) {
    int n = 0;
    for (long tid : tids) n += QFileInfo::exists(QString("/proc/self/task/%1").arg(tid)) ? 1 : 0;
    return n;
}

bool waitFor(const std::function<bool()>& done, int timeoutMs) {
    QElapsedTimer t;
    t.start();
    while (!done() && t.elapsed() < timeoutMs) {
        QCoreApplication::processEvents(QEventLoop::AllEvents, 20);
        QThread::msleep(2);
    }
    return done();
}

bool waitForClouds(sl::app::MainWindow& window, long since, long count, int timeoutMs) {
    return waitFor([&] { return window.cloudsReceived() >= since + count; }, timeoutMs);
}

void clearSettings() {
    QSettings s;
    s.clear();
    s.sync();
}

}  // namespace sl::apptest
