// Shared set-up of the application's Qt Test suites: a private settings store and runtime
// folder per run (the user's configuration is never touched), the xcb platform, VTK's
// surface format, and helpers to wait for clouds and count the process's threads.
#pragma once

#include <QString>
#include <functional>
#include <vector>

namespace sl::app {
class MainWindow;
}

namespace sl::apptest {

// Call first in main(): isolates QSettings (XDG_CONFIG_HOME) and sets the surface format.
void prepareEnvironment(const char* suiteName);
// The private folder that holds this run's settings and outputs.
QString scratchDir();
// Threads of this process right now (from /proc/self/status).
int processThreads();
// How many of the kernel thread ids `tids` still exist in this process.
int aliveThreads(const std::vector<long>& tids);
// Processes events until `done` returns true or `timeoutMs` passes; returns done().
bool waitFor(const std::function<bool()>& done, int timeoutMs);
// Waits until `window` has received `count` more clouds than `since`.
bool waitForClouds(sl::app::MainWindow& window, long since, long count, int timeoutMs);
// Removes every stored setting of the test store.
void clearSettings();

}  // namespace sl::apptest

// Like QTEST_MAIN, with the environment prepared before the QApplication exists.
#define SLAPP_TEST_MAIN(TestClass, suite)                  \
    int main(int argc, char** argv) {                      \
        ::sl::apptest::prepareEnvironment(suite);          \
        QApplication app(argc, argv);                      \
        QApplication::setOrganizationName("SLStudioTest"); \
        QApplication::setApplicationName(suite);           \
        TestClass tc;                                      \
        QTEST_SET_MAIN_SOURCE_PATH                         \
        return QTest::qExec(&tc, argc, argv);              \
    }
