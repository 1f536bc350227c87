// A small thread-safe logger. Library code logs here instead of printing; the GUI's log panel
// and the CLI attach sinks. Each record carries a timestamp and a level.
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

namespace sl {

enum class LogLevel { Debug = 0, Info = 1, Warning = 2, Error = 3 };

struct LogRecord {
    std::chrono::system_clock::time_point time;
    LogLevel level;
    std::string message;

    // "2026-12-14 10:22:03.123 [info] message"
    std::string format() const;
};

class Logger {
public:
    using Sink = std::function<void(const LogRecord&)>;

    static Logger& instance();

    // Returns an id for removeSink. Sinks are called on the logging thread, under no lock
    // the sink could deadlock on (the sink list is copied first).
    int addSink(Sink sink, LogLevel minLevel = LogLevel::Info);
    void removeSink(int id);

    void log(LogLevel level, const std::string& message);

private:
    struct Entry {
        int id;
        LogLevel minLevel;
        std::shared_ptr<Sink> sink;
    };
    std::mutex mutex_;
    std::vector<Entry> sinks_;
    int nextId_ = 1;
};

inline void logDebug(const std::string& m) { Logger::instance().log(LogLevel::Debug, m); }
inline void logInfo(const std::string& m) { Logger::instance().log(LogLevel::Info, m); }
inline void logWarning(const std::string& m) { Logger::instance().log(LogLevel::Warning, m); }
inline void logError(const std::string& m) { Logger::instance().log(LogLevel::Error, m); }

}  // namespace sl
