// The command-line tool's command registry and a small option parser. Each command lives in
// its own file and registers itself with SL_CLI_COMMAND.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/codec/codec.h"

namespace sl::cli {

// Exit codes shared by all commands.
enum ExitCode : int {
    kOk = 0,
    kFailure = 1,       // the work itself failed (e.g. nothing could be reconstructed)
    kUsage = 2,         // bad command line
    kBadInput = 3,      // unreadable or inconsistent input files
    kOutputFailed = 4,  // an output could not be written
};

// Thrown for command-line mistakes; main prints the message and the command's usage.
struct UsageError {
    std::string message;
};

// Parses "--name value", "--name=value", flags "--name" and positional arguments.
class Args {
public:
    Args(const std::vector<std::string>& argv, const std::vector<std::string>& flagNames);

    bool has(const std::string& name) const;
    bool flag(const std::string& name) const { return has(name); }
    std::string get(const std::string& name) const;  // throws UsageError if missing
    std::string get(const std::string& name, const std::string& fallback) const;
    std::vector<std::string> getAll(const std::string& name) const;  // repeated or multi-valued
    int getInt(const std::string& name, int fallback) const;
    // The --dir option (h, v or both; default h) as a CodecDir; throws UsageError.
    CodecDir getDir() const;
    double getDouble(const std::string& name, double fallback) const;
    const std::vector<std::string>& positional() const { return positional_; }
    // Throws UsageError for options not in `known`.
    void allowOnly(const std::vector<std::string>& known) const;

private:
    std::map<std::string, std::vector<std::string>> values_;
    std::vector<std::string> positional_;
};

// "1824x1140" -> {1824, 1140}; throws UsageError.
std::pair<int, int> parseSize(const std::string& text, const std::string& option);

struct Command {
    std::string name;
    std::string summary;
    std::string usage;  // full help text
    std::vector<std::string> flags;  // options that take no value
    std::function<int(const Args&)> run;
};

bool registerCommand(Command c);
const std::map<std::string, Command>& commands();

}  // namespace sl::cli

#define SL_CLI_CONCAT_(a, b) a##b
#define SL_CLI_CONCAT(a, b) SL_CLI_CONCAT_(a, b)
#define SL_CLI_COMMAND(...) \
    static const bool SL_CLI_CONCAT(slCliCommand_, __LINE__) = ::sl::cli::registerCommand(__VA_ARGS__)
