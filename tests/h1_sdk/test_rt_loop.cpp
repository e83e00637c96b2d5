// Real-time loop (absolute deadlines, overrun counting) and the state mailbox.
#include <catch2/catch.hpp>

#include <atomic>
#include <limits>
#include <thread>
#include <vector>

#include "hdc/error.h"
#include "rt_loop.h"

namespace {

void busy_wait(double seconds) {
  const double until = hdc::h1::monotonic_now() + seconds;
  while (hdc::h1::monotonic_now() < until) {
  }
}

}  // namespace

TEST_CASE("rt loop rejects bad periods", "[h1_sdk][rt]") {
  CHECK_THROWS_AS(hdc::h1::RtLoop(0.0), hdc::Error);
  CHECK_THROWS_AS(hdc::h1::RtLoop(-1.0), hdc::Error);
  CHECK_THROWS_AS(hdc::h1::RtLoop(std::numeric_limits<double>::quiet_NaN()), hdc::Error);
  CHECK(hdc::h1::RtLoop(0.002).period() == Approx(0.002));
}

TEST_CASE("rt loop ticks on absolute deadlines and never early", "[h1_sdk][rt]") {
  const double period = 0.002;
  hdc::h1::RtLoop loop(period);
  std::atomic<bool> stop{false};
  std::vector<double> starts;
  starts.reserve(64);
  loop.run(
      [&](double now, uint64_t index) {
        CHECK(index == starts.size());
        starts.push_back(now);
        return starts.size() < 25;
      },
      stop);
  REQUIRE(starts.size() == 25);
  CHECK(loop.stats().ticks == 25);
  // Tick k never starts before deadline k = first deadline + k periods (no overruns here, or
  // the later ticks would be on later deadlines, which is later still).
  const double t0 = loop.stats().first_deadline_s;
  for (size_t k = 0; k < starts.size(); ++k) CHECK(starts[k] >= t0 + k * period - 1e-6);
}

TEST_CASE("rt loop counts an overrun and skips the missed deadlines", "[h1_sdk][rt]") {
  const double period = 0.002;
  hdc::h1::RtLoop loop(period);
  std::atomic<bool> stop{false};
  std::vector<double> starts;
  loop.run(
      [&](double now, uint64_t index) {
        starts.push_back(now);
        if (index == 5) busy_wait(0.007);  // 3.5 periods
        return index < 12;
      },
      stop);
  const hdc::h1::RtStats& s = loop.stats();
  CHECK(s.ticks == 13);
  CHECK(s.overruns >= 1);
  CHECK(s.missed_periods >= 3);  // 7 ms run: deadlines 6, 7, 8 of the grid are gone
  CHECK(s.max_tick_s >= 0.007);
  // No catch-up burst: the tick after the overrun starts after it ended, on a deadline of the
  // original grid at least 9 periods from the first (6, 7, 8 skipped).
  CHECK(starts[6] - starts[5] >= 0.007);
  CHECK(starts[6] >= s.first_deadline_s + 9 * period - 1e-6);
}

TEST_CASE("rt loop stops when the stop flag is set", "[h1_sdk][rt]") {
  hdc::h1::RtLoop loop(0.001);
  std::atomic<bool> stop{false};
  uint64_t n = 0;
  loop.run(
      [&](double, uint64_t) {
        if (++n == 3) stop = true;
        return true;
      },
      stop);
  CHECK(n == 3);
}

TEST_CASE("make_realtime reports why it could not switch to SCHED_FIFO", "[h1_sdk][rt]") {
  // Run in a helper thread so the test runner's own scheduling stays as it is.
  std::string why;
  bool ok = false;
  std::thread t([&] { ok = hdc::h1::make_realtime(10, &why); });
  t.join();
  if (!ok) CHECK_FALSE(why.empty());
}

TEST_CASE("mailbox hands over the newest value once", "[h1_sdk][rt]") {
  hdc::h1::Mailbox<int> box;
  int v = -1;
  CHECK_FALSE(box.read(v));
  box.write(1);
  box.write(2);
  CHECK(box.read(v));
  CHECK(v == 2);
  CHECK_FALSE(box.read(v));
  box.write(3);
  CHECK(box.read(v));
  CHECK(v == 3);
}

TEST_CASE("mailbox never tears a value between threads", "[h1_sdk][rt]") {
  struct Msg {
    uint64_t seq;
    uint64_t payload[32];
  };
  hdc::h1::Mailbox<Msg> box;
  constexpr uint64_t kCount = 200000;
  std::thread producer([&] {
    Msg m;
    for (uint64_t i = 1; i <= kCount; ++i) {
      m.seq = i;
      for (auto& p : m.payload) p = i * 2654435761u;
      box.write(m);
    }
  });
  uint64_t last = 0, reads = 0, torn = 0, backwards = 0;
  Msg got;
  while (last < kCount) {
    if (!box.read(got)) continue;
    ++reads;
    for (auto p : got.payload) torn += p != got.seq * 2654435761u;
    backwards += got.seq <= last;
    last = got.seq;
  }
  producer.join();
  CHECK(torn == 0);
  CHECK(backwards == 0);
  CHECK(reads >= 1);
  CHECK(last == kCount);
}
