// Per-tick cost of the robot side of a control step: forward kinematics of the H1, building
// one observation (3-point and full goal), sampling the reference motion, observation noise.
#include <benchmark/benchmark.h>

#include <vector>

#include "hdc/observation.h"
#ifdef HDC_BENCH_OBS_NOISE  // the injector is hdc::sim's (sim/obs_noise.h): bench/CMakeLists.txt
#include "obs_noise.h"
#endif

#ifndef HDC_SOURCE_DIR
#error "HDC_SOURCE_DIR must be defined"
#endif

namespace {

std::shared_ptr<const hdc::RobotModel> h1() {
  static const auto model = hdc::RobotModel::load(std::string(HDC_SOURCE_DIR) + "/robots/h1/h1.json");
  return model;
}

hdc::RobotState home_state() {
  hdc::RobotState s(19);
  s.q = h1()->spec().home_q();
  s.root_pos = h1()->spec().home_root_pos;
  return s;
}

hdc::ReferenceMotion wave() {
  hdc::MotionClip c;
  c.q.resize(19, 90);
  for (int f = 0; f < 90; ++f) {
    c.root_pos.emplace_back(0.01 * f, 0, 0.98);
    c.root_quat.emplace_back(Eigen::AngleAxisd(0.01 * f, Eigen::Vector3d::UnitZ()));
    c.q.col(f) = h1()->spec().home_q();
    c.q(11, f) = 0.02 * f;
  }
  return hdc::ReferenceMotion(c, h1(), 0.02);
}

}  // namespace

static void BM_ForwardKinematics(benchmark::State& state) {
  hdc::Kinematics kin(h1());
  const hdc::RobotState s = home_state();
  for (auto _ : state) {
    kin.forward(s.root_pos, s.root_quat, s.q);
    benchmark::DoNotOptimize(kin.position(22));
  }
}
BENCHMARK(BM_ForwardKinematics);

static void BM_ObservationBuild(benchmark::State& state) {
  const auto set = state.range(0) == 0 ? hdc::BodySet::ThreePoint : hdc::BodySet::Full;
  hdc::ObservationBuilder b(h1(), set);
  const hdc::ReferenceMotion m = wave();
  hdc::MotionSample ref = m.make_sample();
  m.sample(0.5, ref);
  const hdc::RobotState s = home_state();
  std::vector<float> out(static_cast<std::size_t>(b.dim()));
  for (auto _ : state) {
    benchmark::DoNotOptimize(b.build(s, ref, out.data()));
    benchmark::ClobberMemory();
  }
  state.SetLabel(hdc::body_set_name(set));
}
BENCHMARK(BM_ObservationBuild)->Arg(0)->Arg(1);

static void BM_ReferenceSample(benchmark::State& state) {
  const hdc::ReferenceMotion m = wave();
  hdc::MotionSample ref = m.make_sample();
  double t = 0;
  for (auto _ : state) {
    m.sample(t, ref);
    t = t > 2.5 ? 0.0 : t + 0.02;
    benchmark::DoNotOptimize(ref.body_pos.data());
  }
}
BENCHMARK(BM_ReferenceSample);

#ifdef HDC_BENCH_OBS_NOISE
static void BM_ObservationNoise(benchmark::State& state) {
  const hdc::ObservationNoise noise(hdc::ObservationLayout::make(19, 23));
  hdc::Rng rng(1);
  std::vector<float> obs(251, 0.0f);
  for (auto _ : state) {
    noise.apply(obs.data(), rng);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_ObservationNoise);
#endif

BENCHMARK_MAIN();
