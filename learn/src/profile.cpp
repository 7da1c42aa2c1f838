#include "learn/profile.h"

#include <time.h>

#include <mutex>
#include <unordered_map>

namespace learn::profile {
namespace detail {
std::atomic<bool> g_enabled{false};

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

namespace {
std::mutex g_mutex;
std::vector<Entry> g_entries;
std::unordered_map<std::string, size_t> g_index;
}  // namespace

void add(const std::string& who, const char* what, double seconds) {
  std::string key = who;
  // Layers pass their weight's name; the piece belongs to the layer.
  if (key.size() > 7 && key.compare(key.size() - 7, 7, ".weight") == 0) key.resize(key.size() - 7);
  key += '/';
  key += what;
  std::lock_guard<std::mutex> lock(g_mutex);
  auto [it, fresh] = g_index.try_emplace(key, g_entries.size());
  if (fresh) g_entries.push_back({key, 0.0, 0});
  Entry& e = g_entries[it->second];
  e.seconds += seconds;
  ++e.calls;
}
}  // namespace detail

void enable(bool on) { detail::g_enabled.store(on, std::memory_order_relaxed); }

void reset() {
  std::lock_guard<std::mutex> lock(detail::g_mutex);
  detail::g_entries.clear();
  detail::g_index.clear();
}

std::vector<Entry> entries() {
  std::lock_guard<std::mutex> lock(detail::g_mutex);
  return detail::g_entries;
}

}  // namespace learn::profile
