// Cost of the action-buffer bookkeeping alone (posterior jumps, RNG, pop/append) per tick,
// with a trivial denoiser: the overhead the network time adds to.
#include <benchmark/benchmark.h>

#include "hdc/action_buffer.h"

static void BM_ActionBufferTick(benchmark::State& state) {
  hdc::ScheduleConfig sc;
  sc.num_levels = 16;
  hdc::NoiseSchedule schedule(sc);
  hdc::ActionBufferConfig bc;
  bc.action_dim = 19;
  bc.action_horizon = 4;
  bc.evals_per_tick = static_cast<int>(state.range(0));
  hdc::ActionBuffer buffer(schedule, bc);
  float action[19];
  auto denoise = [](const float* noisy, const int*, float* pred) {
    for (int i = 0; i < 4 * 19; ++i) pred[i] = 0.5f * noisy[i];
  };
  for (auto _ : state) {
    buffer.tick(denoise, action);
    benchmark::DoNotOptimize(action);
  }
}
BENCHMARK(BM_ActionBufferTick)->Arg(1)->Arg(2)->Arg(4);

BENCHMARK_MAIN();
