#include "core/util/log.h"

#include <ctime>

namespace sl {

std::string LogRecord::format() const {
    const std::time_t t = std::chrono::system_clock::to_time_t(time);
    std::tm tm{};
    localtime_r(&t, &tm);
    const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                        time.time_since_epoch()).count() % 1000;
    char stamp[64];
    std::strftime(stamp, sizeof stamp, "%Y-%m-%d %H:%M:%S", &tm);
    static const char* names[] = {"debug", "info", "warning", "error"};
    char buf[96];
    std::snprintf(buf, sizeof buf, "%s.%03d [%s] ", stamp, static_cast<int>(ms),
                  names[static_cast<int>(level)]);
    return buf + message;
}

Logger& Logger::instance() {
    static Logger logger;
    return logger;
}

int Logger::addSink(Sink sink, LogLevel minLevel) {
    std::lock_guard<std::mutex> lock(mutex_);
    const int id = nextId_++;
    sinks_.push_back({id, minLevel, std::make_shared<Sink>(std::move(sink))});
    return id;
}

void Logger::removeSink(int id) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto it = sinks_.begin(); it != sinks_.end(); ++it)
        if (it->id == id) {
            sinks_.erase(it);
            return;
        }
}

void Logger::log(LogLevel level, const std::string& message) {
    std::vector<Entry> sinks;
    {
        std::lock_guard<std::mutex> lock(mutex_);
        sinks = sinks_;
    }
    if (sinks.empty()) return;
    const LogRecord record{std::chrono::system_clock::now(), level, message};
    for (const auto& e : sinks)
        if (level >= e.minLevel) (*e.sink)(record);
}

}  // namespace sl
