// Per-piece thread-CPU-time accounting of the learn module's training steps
// (learn_bench vaeprof): off unless a benchmark turns it on, and then one
// clock read per scope, so the numbers are those of the real code path.
// CPU time rather than wall time: the machines these runs share are loaded.
#pragma once

#include <atomic>
#include <string>
#include <vector>

namespace learn::profile {

struct Entry {
  std::string name;  // "<layer>/<piece>", e.g. "vae.encoder.1/dW"
  double seconds = 0;
  long calls = 0;
};

void enable(bool on);
void reset();
std::vector<Entry> entries();  // in order of first use

namespace detail {
extern std::atomic<bool> g_enabled;
double thread_cpu_s();
void add(const std::string& who, const char* what, double seconds);
}  // namespace detail

inline bool enabled() { return detail::g_enabled.load(std::memory_order_relaxed); }

// Charges the time from construction to destruction (or to stop()) to
// who/what. Scopes must not nest: each second is charged once.
class Scope {
 public:
  Scope(const std::string& who, const char* what) : who_(who), what_(what) {
    if (enabled()) t0_ = detail::thread_cpu_s();
  }
  ~Scope() { stop(); }
  void stop() {
    if (t0_ >= 0) detail::add(who_, what_, detail::thread_cpu_s() - t0_);
    t0_ = -1;
  }
  Scope(const Scope&) = delete;
  Scope& operator=(const Scope&) = delete;

 private:
  const std::string& who_;
  const char* what_;
  double t0_ = -1;
};

}  // namespace learn::profile
