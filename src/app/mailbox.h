// A one-slot "latest value" mailbox between pipeline stages. A producer that finds the slot
// full replaces the older item (counted as dropped), so a slow consumer never builds a queue
// and always works on the newest data. put() reports whether the slot was empty: only then
// does the producer need to wake the consumer, so at most one wake-up is ever pending.
#pragma once

#include <atomic>
#include <mutex>
#include <optional>
#include <utility>

namespace sl::app {

template <class T>
class LatestMailbox {
  public:
    // Stores `value`; returns true when the slot was empty (the consumer must be woken).
    bool put(T value) {
        std::lock_guard<std::mutex> lock(mutex_);
        const bool wasEmpty = !slot_.has_value();
        if (!wasEmpty) dropped_.fetch_add(1, std::memory_order_relaxed);
        slot_ = std::move(value);
        return wasEmpty;
    }

    // Takes the newest item, leaving the slot empty.
    std::optional<T> take() {
        std::lock_guard<std::mutex> lock(mutex_);
        std::optional<T> out = std::move(slot_);
        slot_.reset();
        return out;
    }

    void clear() {
        std::lock_guard<std::mutex> lock(mutex_);
        slot_.reset();
    }

    bool empty() const {
        std::lock_guard<std::mutex> lock(mutex_);
        return !slot_.has_value();
    }

    // Items replaced before anyone took them.
    long dropped() const { return dropped_.load(std::memory_order_relaxed); }

  private:
    mutable std::mutex mutex_;
    std::optional<T> slot_;
    std::atomic<long> dropped_{0};
};

}  // namespace sl::app
