// Real-time loop helpers (rt_loop.h).
#include "rt_loop.h"

#include <errno.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "hdc/error.h"

namespace hdc::h1 {

double monotonic_now() noexcept {
  timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

RtLoop::RtLoop(double period_s) {
  if (!(period_s > 0.0) || !std::isfinite(period_s) || period_s > 10.0)
    throw Error(Status::InvalidArgument, "rt loop: period " + std::to_string(period_s) + " s must be in (0, 10]");
  period_ns_ = static_cast<int64_t>(std::llround(period_s * 1e9));
  if (period_ns_ < 1) period_ns_ = 1;
}

int64_t RtLoop::now_ns() noexcept {
  timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return to_ns(t);
}

void RtLoop::sleep_until(const timespec& deadline) noexcept {
  // Absolute deadline: an interrupted sleep just resumes towards the same instant.
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, nullptr) == EINTR) {
  }
}

void RtLoop::note_wake(int64_t late_ns) noexcept {
  stats_.max_wake_late_s = std::max(stats_.max_wake_late_s, static_cast<double>(std::max<int64_t>(late_ns, 0)) * 1e-9);
}

void RtLoop::note_tick(int64_t run_ns) noexcept {
  ++stats_.ticks;
  stats_.max_tick_s = std::max(stats_.max_tick_s, static_cast<double>(run_ns) * 1e-9);
}

void RtLoop::advance(timespec& deadline, int64_t end_ns) noexcept {
  int64_t next = to_ns(deadline) + period_ns_;
  if (end_ns > next) {
    ++stats_.overruns;
    const int64_t skip = (end_ns - next) / period_ns_ + 1;  // first deadline still in the future
    stats_.missed_periods += static_cast<uint64_t>(skip);
    next += skip * period_ns_;
  }
  deadline.tv_sec = static_cast<time_t>(next / 1000000000);
  deadline.tv_nsec = static_cast<long>(next % 1000000000);
}

bool make_realtime(int priority, std::string* why) {
  bool ok = true;
  sched_param sp{};
  sp.sched_priority = priority;
  if (const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp); err != 0) {
    ok = false;
    if (why) *why = std::string("SCHED_FIFO: ") + std::strerror(err);
  }
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    const int err = errno;
    if (why) *why += std::string(ok ? "" : "; ") + "mlockall: " + std::strerror(err);
    ok = false;
  }
  return ok;
}

}  // namespace hdc::h1
