// One immutable object per key, built on first use and shared by every caller (thread-safe):
// for tables that depend only on a few parameters (a projector γ, an axis length) and cost
// more to build than a decode can afford each time.
//
//   const Table& t = sl::sharedByKey<Table>(length, [&] { return Table(length); });
//
// Each call site has its own cache (the factory's type is part of the instantiation).
#pragma once

#include <map>
#include <memory>
#include <mutex>

namespace sl {

template <class T, class Key, class Make>
const T& sharedByKey(const Key& key, Make&& make) {
    static std::mutex mu;
    static std::map<Key, std::unique_ptr<const T>> cache;
    const std::lock_guard<std::mutex> lock(mu);
    auto& slot = cache[key];
    if (!slot) slot = std::make_unique<const T>(make());
    return *slot;
}

}  // namespace sl
