#include "support/test_support.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <random>
#include <vector>

namespace fs = std::filesystem;

namespace sl::test {

std::string dataDir() {
    if (const char* env = std::getenv("SLSTUDIO_DATA"); env && *env) return env;
    return SLSTUDIO_DATA_DIR;
}

std::string examplePath(const std::string& sub) {
    return (fs::path(dataDir()) / "slstudio-example" / sub).string();
}

bool haveExampleData() {
    std::error_code ec;
    return fs::exists(examplePath("skull_2x3/frameSeq_00.bmp"), ec) &&
           fs::exists(examplePath("calibration/calibration.xml"), ec);
}

bool inCi() {
    const char* ci = std::getenv("CI");
    return ci && std::string(ci) == "true";
}

std::string cliPath() {
    if (const char* env = std::getenv("SLSTUDIO_CLI"); env && *env) return env;
    return SLSTUDIO_CLI_PATH;
}

int runCommand(const std::string& command, std::string* output) {
    const std::string full = command + " 2>&1";
    FILE* pipe = popen(full.c_str(), "r");
    if (!pipe) return -1;
    std::string out;
    char buf[4096];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) out.append(buf, n);
    const int status = pclose(pipe);
    if (output) *output = out;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

namespace {
struct TempDirs {
    std::mutex mutex;
    std::vector<fs::path> dirs;
    ~TempDirs() {
        for (const auto& d : dirs) {
            std::error_code ec;
            fs::remove_all(d, ec);
        }
    }
};
TempDirs& tempDirs() {
    static TempDirs t;
    return t;
}
}  // namespace

std::string makeTempDir(const std::string& tag) {
    std::random_device rd;
    fs::path p;
    do {
        p = fs::temp_directory_path() / ("slstudio-test-" + tag + "-" + std::to_string(rd()));
    } while (fs::exists(p));
    fs::create_directories(p);
    std::lock_guard<std::mutex> lock(tempDirs().mutex);
    tempDirs().dirs.push_back(p);
    return p.string();
}

}  // namespace sl::test
