// Per-tick cost of the deployment path without the policy: the safety layer alone, the LowCmd
// CRC, and a whole H1Adapter::tick (LowState decode + pelvis estimate + safety + LowCmd + CRC).
#include <benchmark/benchmark.h>

#include <string>

#include "h1_adapter.h"
#include "hdc/safety.h"
#include "transport.h"

namespace {

std::shared_ptr<const hdc::RobotModel> h1() {
  static const auto m = hdc::RobotModel::load(std::string(HDC_SOURCE_DIR) + "/robots/h1/h1.json");
  return m;
}

}  // namespace

static void BM_SafetyTick(benchmark::State& state) {
  const hdc::RobotSpec& spec = h1()->spec();
  hdc::SafetyMonitor m(hdc::safety_limits(spec));
  const Eigen::VectorXd q = spec.home_q(), qd = Eigen::VectorXd::Zero(19), kp = spec.kp(), kd = spec.kd();
  m.arm(q);
  Eigen::VectorXd target(19);
  const Eigen::Vector3d g(0, 0, -1);
  double t = 0.0;
  for (auto _ : state) {
    t += 0.02;
    uint32_t f = m.check_state({q, qd, g, t}, t);
    target = q;
    target[3] += 0.01;
    f |= m.filter_targets(target, 0.02);
    f |= m.clamp_pd_target(target, q, qd, kp, kd);
    benchmark::DoNotOptimize(f);
    benchmark::DoNotOptimize(target.data());
  }
}
BENCHMARK(BM_SafetyTick);

static void BM_LowCmdCrc(benchmark::State& state) {
  bool weak[hdc::h1::kNumMotors] = {};
  hdc::h1::LowCmd cmd = hdc::h1::make_low_cmd(weak);
  for (auto _ : state) {
    cmd.motor_cmd[0].q += 1e-6f;
    hdc::h1::seal(cmd);
    benchmark::DoNotOptimize(cmd.crc);
  }
}
BENCHMARK(BM_LowCmdCrc);

static void BM_AdapterTick(benchmark::State& state) {
  hdc::h1::HoldPosePolicy policy;
  hdc::h1::AdapterConfig cfg;
  cfg.zero_torque_s = 0.0;
  cfg.blend_s = 0.02;
  hdc::h1::H1Adapter adapter(h1(), policy, cfg);
  hdc::h1::FakeRobot robot;
  double now = 0.0;
  robot.advance(0.0, now);
  hdc::h1::LowState s{};
  hdc::h1::LowCmd c{};
  hdc::h1::TickReport r;
  for (int i = 0; i < 10; ++i) {  // into Control
    hdc::h1::step_once(robot, adapter, now, s, c, r);
    now += 0.02;
    robot.advance(0.02, now);
  }
  if (adapter.phase() != hdc::h1::Phase::Control) state.SkipWithError("adapter not in control");
  robot.receive(s, now);
  for (auto _ : state) {
    now += 1e-4;  // fresh stamps, no watchdog trip
    r = adapter.tick(s, now, now, c);
    benchmark::DoNotOptimize(c.crc);
  }
  if (adapter.phase() != hdc::h1::Phase::Control) state.SkipWithError("left control");
}
BENCHMARK(BM_AdapterTick);

BENCHMARK_MAIN();
