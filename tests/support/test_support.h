// Helpers shared by the tests: where the example data is, and how to skip without it.
#pragma once

#include <string>

#include <gtest/gtest.h>

namespace sl::test {

// $SLSTUDIO_DATA if set, else the build-time default (../shared/data beside the project).
std::string dataDir();
// dataDir()/slstudio-example/<sub>.
std::string examplePath(const std::string& sub);
// True when the example data is present.
bool haveExampleData();
// True when running under CI=true (absence of data is then a failure, not a skip).
bool inCi();
// Path of the slstudio-cli binary under test.
std::string cliPath();
// Runs a shell command, returns its exit status; stdout+stderr go to *output if given.
int runCommand(const std::string& command, std::string* output = nullptr);
// A fresh, empty temporary folder removed at process exit.
std::string makeTempDir(const std::string& tag);

}  // namespace sl::test

// Skips the test when the example data is absent, or fails under CI=true.
#define SL_REQUIRE_EXAMPLE_DATA()                                                           \
    do {                                                                                     \
        if (!::sl::test::haveExampleData()) {                                                \
            if (::sl::test::inCi())                                                          \
                FAIL() << "example data missing at " << ::sl::test::dataDir()                \
                       << " (CI=true: the data is required)";                                \
            GTEST_SKIP() << "example data not found at " << ::sl::test::dataDir()            \
                         << "; set SLSTUDIO_DATA to run this test";                          \
        }                                                                                    \
    } while (0)
