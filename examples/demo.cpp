// hdc-demo — the streaming action buffer of HDC running a control loop at 50 Hz rates.
//
// It runs Algorithm 1 (partial denoising per tick, pop the clean action, append a fresh one)
// with an analytic "denoiser" that predicts a smooth joint-space wave, and prints actions and
// tick latency: the buffer alone, without a trained model (hdc-track runs the shipped ones).
// `hdc-demo --help` lists the options.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "cli.h"
#include "hdc/action_buffer.h"

namespace {

struct DemoRun {
  int ticks = 250;
  uint64_t seed = 1;
};

// The loop: every 25th tick's action printed, then the tick latency.
int run(const DemoRun& r) {
  hdc::ScheduleConfig sc;  // docs/design.md defaults: N = 16, squaredcos_cap_v2
  const hdc::NoiseSchedule schedule(sc);
  hdc::ActionBufferConfig bc;
  bc.action_dim = 19;
  bc.action_horizon = 4;
  bc.evals_per_tick = 1;
  bc.seed = r.seed;
  hdc::ActionBuffer buffer(schedule, bc);

  const double dt = 0.02;
  int tick = 0;
  // Predicts x̂_0 = a 0.5 Hz wave per joint, phase-shifted per joint, for each future slot.
  auto denoise = [&](const float*, const int*, float* pred) {
    for (int i = 0; i < bc.action_horizon; ++i)
      for (int j = 0; j < bc.action_dim; ++j)
        pred[i * bc.action_dim + j] = static_cast<float>(0.5 * std::sin(2 * M_PI * 0.5 * (tick + i) * dt + 0.3 * j));
  };

  std::vector<double> us;
  us.reserve(static_cast<size_t>(r.ticks));
  float action[19];
  std::printf("hdc-demo: streaming action buffer (N=16, T_a=4, E=1) with an analytic denoiser\n\n");
  std::printf(" tick   a[0]     a[3]     a[11]    a[15]\n");
  for (tick = 0; tick < r.ticks; ++tick) {
    const auto t0 = std::chrono::steady_clock::now();
    buffer.tick(denoise, action);
    us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    if (tick % 25 == 0)
      std::printf("%5d %8.4f %8.4f %8.4f %8.4f\n", tick, action[0], action[3], action[11], action[15]);
  }
  std::sort(us.begin(), us.end());
  std::printf("\ntick latency (buffer only): p50 %.2f us, p99 %.2f us, max %.2f us over %zu ticks\n",
              us[us.size() / 2], us[us.size() * 99 / 100], us.back(), us.size());
  return hdc::cli::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  const DemoRun d;
  hdc::cli::Args args("hdc-demo",
                      "The streaming action buffer (Algorithm 1) in a 50 Hz loop with an analytic denoiser: actions and "
                      "tick latency, no model.",
                      {{"ticks", "N", "control ticks, in [1, 1000000]", std::to_string(d.ticks)},
                       {"seed", "S", "seed of the buffer's noise, an integer >= 0", std::to_string(d.seed)}});
  DemoRun r;
  return hdc::cli::run_main(
      args, argc, argv,
      [&] {
        r.ticks = args.get_int("ticks", d.ticks, 1, 1000000);
        r.seed = args.get_u64("seed", d.seed);
      },
      [&] { return run(r); });
}
