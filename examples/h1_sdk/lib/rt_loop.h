// rt_loop.h — a periodic real-time loop with absolute deadlines, and a wait-free mailbox for
// handing the newest message from a receive thread to the loop.
//
// RtLoop sleeps with clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME) until t0 + k·period, so
// the period does not drift with the tick's own run time. A tick that ends after its next
// deadline is an overrun: it is counted, and the deadlines it missed are skipped (never run in
// a burst to catch up).
#pragma once

#include <time.h>

#include <atomic>
#include <cstdint>
#include <string>

namespace hdc::h1 {

// CLOCK_MONOTONIC in seconds.
double monotonic_now() noexcept;

struct RtStats {
  double first_deadline_s = 0.0; // monotonic time of deadline 0 (deadline k = this + k·period)
  uint64_t ticks = 0;
  uint64_t overruns = 0;        // ticks that ended after the next deadline
  uint64_t missed_periods = 0;  // deadlines skipped because of overruns
  double max_tick_s = 0.0;      // longest tick run time
  double max_wake_late_s = 0.0; // largest delay between a deadline and the tick starting
};

class RtLoop {
 public:
  // period_s must be > 0 (throws hdc::Error otherwise).
  explicit RtLoop(double period_s);
  double period() const noexcept { return static_cast<double>(period_ns_) * 1e-9; }
  const RtStats& stats() const noexcept { return stats_; }

  // Calls tick(now_s, index) at absolute deadlines until it returns false or stop becomes true.
  template <class Tick>
  void run(Tick&& tick, const std::atomic<bool>& stop) {
    timespec deadline;
    clock_gettime(CLOCK_MONOTONIC, &deadline);
    stats_.first_deadline_s = static_cast<double>(to_ns(deadline)) * 1e-9;
    for (uint64_t index = 0; !stop.load(std::memory_order_relaxed); ++index) {
      sleep_until(deadline);
      const int64_t start = now_ns();
      const int64_t dl = to_ns(deadline);
      note_wake(start - dl);
      const bool go_on = tick(static_cast<double>(start) * 1e-9, index);
      const int64_t end = now_ns();
      note_tick(end - start);
      advance(deadline, end);
      if (!go_on) break;
    }
  }

 private:
  static int64_t to_ns(const timespec& t) noexcept { return int64_t(t.tv_sec) * 1000000000 + t.tv_nsec; }
  static int64_t now_ns() noexcept;
  static void sleep_until(const timespec& deadline) noexcept;
  void note_wake(int64_t late_ns) noexcept;
  void note_tick(int64_t run_ns) noexcept;
  // Moves the deadline one period on, or past `end` if the tick overran.
  void advance(timespec& deadline, int64_t end_ns) noexcept;

  int64_t period_ns_;
  RtStats stats_;
};

// Best effort real-time setup of the calling thread: SCHED_FIFO at `priority` and mlockall.
// Returns false with the reason (e.g. missing CAP_SYS_NICE) in *why; the loop still works.
bool make_realtime(int priority, std::string* why);

// Single-producer single-consumer "latest value" mailbox (triple buffer): write() never waits,
// read() gets the newest complete value. T must be trivially copyable.
template <class T>
class Mailbox {
 public:
  void write(const T& value) noexcept {
    buf_[back_] = value;
    // Publish the back buffer as the middle one; mark it fresh.
    const unsigned old = middle_.exchange(back_ | kFresh, std::memory_order_acq_rel);
    back_ = old & kIndex;
  }
  // Copies the newest value into out; false if nothing new arrived since the last read.
  bool read(T& out) noexcept {
    if (!(middle_.load(std::memory_order_relaxed) & kFresh)) return false;
    const unsigned old = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = old & kIndex;
    out = buf_[front_];
    return true;
  }

 private:
  static constexpr unsigned kFresh = 4u, kIndex = 3u;
  T buf_[3]{};
  unsigned back_ = 0, front_ = 1;   // owned by the producer / the consumer
  std::atomic<unsigned> middle_{2}; // shared: index | kFresh
};

}  // namespace hdc::h1
