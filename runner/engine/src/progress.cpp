#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <unistd.h>

#include "engine/stage.h"

namespace runner {
namespace {
int64_t now_ns() {
  // Progress display only; never reaches a result.
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
}  // namespace

Progress::Progress() {
  if (const char* fd = std::getenv("PERNAV_PROGRESS_FD")) fd_ = std::atoi(fd);
}

void Progress::start(const std::string& unit, int64_t total) {
  unit_ = unit;
  total_ = total;
  last_sent_ns_ = 0;
  send(0, true);
}

void Progress::update(int64_t done) { send(done, false); }

void Progress::finish() { send(total_, true); }

void Progress::send(int64_t done, bool force) {
  const int64_t t = now_ns();
  if (!force && t - last_sent_ns_ < 200'000'000) return;
  last_sent_ns_ = t;
  char line[256];
  int n = std::snprintf(line, sizeof line, "{\"done\":%lld,\"total\":%lld,\"unit\":\"%s\"}\n",
                        (long long)done, (long long)total_, unit_.c_str());
  if (fd_ >= 0) {
    if (::write(fd_, line, size_t(n)) < 0) fd_ = -1;  // the runner went away: carry on silently
  } else {
    std::fprintf(stderr, "progress: %lld / %lld %s\n", (long long)done, (long long)total_, unit_.c_str());
  }
}

}  // namespace runner
