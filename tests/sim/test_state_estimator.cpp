// The sensing oracle's state estimator (state_estimator.h): the filter is stable, converges on a
// standing robot under the paper's sensor noise, and resets cleanly.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "demo_references.h"
#include "oracle_policy.h"
#include "sim_fixture.h"
#include "state_estimator.h"
#include "track.h"

using namespace hdc::sim;
using hdc_test::robot;
using hdc_test::sim_model;

namespace {
OracleConfig sensing_config(double level) {
  OracleConfig c = oracle_config_for(*sim_model());
  c.sensing = true;
  c.estimator.level = level;
  return c;
}
}  // namespace

TEST_CASE("state estimator: the filter's error dynamics are stable", "[estimator]") {
  for (double level : {0.0, 1.0}) {
    Oracle oracle(sim_model()->model(), sensing_config(level));
    REQUIRE(oracle.estimator() != nullptr);
    INFO("level " << level << " radius " << oracle.estimator()->radius());
    CHECK(oracle.estimator()->radius() < 1.0);
  }
}

namespace {
DemoReferences& demos() {
  static DemoReferences d(robot()->spec());
  return d;
}

// Worst estimate error over an episode of the sensing oracle: joint angles [rad] and pelvis
// tilt [rad] against the simulator's truth, checked every tick.
struct EstimateError {
  double joint = 0, tilt = 0, height = 0;
};

class Watch : public SimPolicy {
 public:
  explicit Watch(OraclePolicy& inner) : inner_(inner) {}
  std::string name() const override { return inner_.name(); }
  void bind(Sim& sim, const hdc::ReferenceMotion& ref) override {
    SimPolicy::bind(sim, ref);
    inner_.bind(sim, ref);
  }
  hdc::Status reset(const hdc::RobotState& s) override { return inner_.reset(s); }
  hdc::Status act(const hdc::RobotState& s, double t, Eigen::Ref<Eigen::VectorXd> targets) override {
    const hdc::Status st = inner_.act(s, t, targets);
    const mjData* e = inner_.oracle().estimate();
    const mjData* d = sim().data();
    const mjModel* m = sim().model();
    double dq[64];
    mj_differentiatePos(m, dq, 1.0, d->qpos, e->qpos);
    for (int k = 6; k < m->nv; ++k) err.joint = std::max(err.joint, std::abs(dq[k]));
    err.tilt = std::max({err.tilt, std::abs(dq[3]), std::abs(dq[4])});
    err.height = std::max(err.height, std::abs(dq[2]));
    return st;
  }
  EstimateError err;

 private:
  OraclePolicy& inner_;
};
}  // namespace

TEST_CASE("sensing oracle: exact sensors track the demo motions like the privileged oracle", "[estimator]") {
  for (DemoMotion mo : {DemoMotion::ArmWaves, DemoMotion::KneeBends, DemoMotion::BoxingTwist}) {
    INFO(demo_motion_name(mo));
    const hdc::ReferenceMotion ref(demos().clip(mo, 4.0), robot(), 0.02);
    OraclePolicy sensing(sim_model(), ref, sensing_config(0.0));
    Watch watch(sensing);
    Sim sim(sim_model(), SimOptions{});
    const MotionResult r = track_motion(sim, watch, ref, "demo").metrics;
    CHECK(r.success);
    CHECK(watch.err.joint < 1e-3);
    CHECK(watch.err.tilt < 1e-3);
    CHECK(watch.err.height < 1e-3);
  }
}

TEST_CASE("sensing oracle: under the paper's sensor noise the estimate stays within the noise", "[estimator]") {
  const hdc::ReferenceMotion ref(demos().clip(DemoMotion::ArmWaves, 3.0), robot(), 0.02);
  OraclePolicy sensing(sim_model(), ref, sensing_config(1.0));
  Watch watch(sensing);
  SimOptions o;
  o.obs_noise_level = 1.0;  // clean dynamics, noisy sensors: the estimator alone is tested
  Sim sim(sim_model(), o);
  const MotionResult r = track_motion(sim, watch, ref, "demo").metrics;
  INFO("joint " << watch.err.joint << " tilt " << watch.err.tilt << " height " << watch.err.height);
  CHECK(r.success);
  // The encoders' noise is ±0.01 rad, the IMU's gravity ±0.1 (≈ 0.1 rad of tilt).
  CHECK(watch.err.joint < 0.02);
  CHECK(watch.err.tilt < 0.02);
  CHECK(watch.err.height < 0.005);
}

TEST_CASE("sensing oracle: reset starts the estimate at the new state", "[estimator]") {
  const hdc::ReferenceMotion ref(demos().clip(DemoMotion::KneeBends, 2.0), robot(), 0.02);
  OraclePolicy sensing(sim_model(), ref, sensing_config(1.0));
  SimOptions o;
  o.obs_noise_level = 1.0;
  Sim sim(sim_model(), o);
  track_motion(sim, sensing, ref, "demo");
  // A second episode from another pose: the estimate is exactly the new start, not the old one.
  Eigen::VectorXd q = sim_model()->robot().home_q;
  q[3] += 0.2;  // left knee
  sim.reset(Eigen::Vector3d(0.5, -0.3, 0.98), Eigen::Quaterniond::Identity(), q);
  sensing.bind(sim, ref);
  REQUIRE(sensing.reset(sim.state()) == hdc::Status::Ok);
  const mjData* e = sensing.oracle().estimate();
  for (int k = 0; k < sim.model()->nq; ++k) CHECK(e->qpos[k] == sim.data()->qpos[k]);
  for (int k = 0; k < sim.model()->nv; ++k) CHECK(e->qvel[k] == sim.data()->qvel[k]);
}

TEST_CASE("sensing oracle: a bad reading is refused and leaves the estimate alone", "[estimator]") {
  Oracle oracle(sim_model()->model(), sensing_config(1.0));
  Sim sim(sim_model(), SimOptions{});
  const RobotConfig& rc = sim_model()->robot();
  sim.reset(rc.home_root_pos, Eigen::Quaterniond::Identity(), rc.home_q);
  oracle.reset(sim.data());
  hdc::MotionSample ref;
  ref.root_pos = rc.home_root_pos;
  ref.q = rc.home_q;
  SensorReading y(oracle.num_joints());
  y.read(sim.state());
  std::vector<double> targets(static_cast<std::size_t>(oracle.num_joints()), 0.0);
  SensorReading short_y(3);
  CHECK(oracle.act(short_y, ref, targets.data()) == hdc::Status::Shape);
  y.gyro[1] = std::nan("");
  CHECK(oracle.act(y, ref, targets.data()) == hdc::Status::NonFinite);
  // A privileged tick on a sensing oracle is refused too.
  CHECK(oracle.act(sim.model(), sim.data(), ref, targets.data()) == hdc::Status::State);
  for (int k = 0; k < sim.model()->nq; ++k) CHECK(oracle.estimate()->qpos[k] == sim.data()->qpos[k]);
}
