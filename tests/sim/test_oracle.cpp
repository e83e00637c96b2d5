// The privileged oracle keeps the H1 standing and tracking on the demo motions: a bare MuJoCo
// loop that applies only the PD torques of the oracle's targets (clipped, through a latency
// queue), so nothing but joint torques reaches the robot.
#include <catch2/catch.hpp>

#include <cmath>
#include <deque>
#include <string>
#include <vector>

#include "demo_references.h"
#include "oracle.h"

using namespace hdc::sim;

namespace {

struct ModelHolder {
  mjModel* m = nullptr;
  ModelHolder() {
    char err[1000] = "";
    m = mj_loadXML((std::string(HDC_SOURCE_DIR) + "/robots/h1/h1.xml").c_str(), nullptr, err, sizeof err);
    if (!m) FAIL("cannot load h1.xml: " << err);
  }
  ~ModelHolder() { mj_deleteModel(m); }
};

const ModelHolder& h1() {
  static ModelHolder holder;
  return holder;
}

struct Outcome {
  bool upright = true;
  double mean_body_err = 0;  // mean over ticks and the 20 real bodies, root-relative [m]
  double final_height_err = 0;
  std::vector<double> first_targets;
};

enum class Policy { Oracle, PlainPd };

// Runs `seconds` of a demo motion. mass_scale perturbs the plant only (the oracle keeps its
// nominal copy); latency_steps delays targets like the adapter's queue.
Outcome run(Oracle* oracle, Policy policy, DemoMotion motion, double seconds, int latency_steps, double mass_scale) {
  const mjModel* nominal = h1().m;
  mjModel* m = mj_copyModel(nullptr, nominal);
  for (int b = 1; b < m->nbody; ++b) {
    m->body_mass[b] *= mass_scale;
    for (int k = 0; k < 3; ++k) m->body_inertia[3 * b + k] *= mass_scale;
  }
  mjData* d = mj_makeData(m);
  mjData* refd = mj_makeData(m);
  const OracleConfig cfg = OracleConfig::h1();
  std::vector<int> qa, da;
  for (const auto& name : cfg.joint_names) {
    const int j = mj_name2id(m, mjOBJ_JOINT, name.c_str());
    qa.push_back(m->jnt_qposadr[j]);
    da.push_back(m->jnt_dofadr[j]);
  }
  hdc::MotionSample ref;
  demo_reference(motion, 0, ref);
  d->qpos[2] = ref.root_pos.z();
  for (int i = 0; i < 19; ++i) d->qpos[qa[i]] = ref.q[i];
  mj_forward(m, d);
  if (oracle) oracle->reset(d, latency_steps);
  std::deque<std::vector<double>> queue(latency_steps + 1, std::vector<double>(ref.q.data(), ref.q.data() + 19));
  std::vector<double> a(19);
  Outcome out;
  long n = 0;
  const int ticks = static_cast<int>(std::lround(seconds / 0.02));
  for (int k = 0; k < ticks && out.upright; ++k) {
    if (policy == Policy::Oracle) {
      demo_reference(motion, d->time + oracle->lookahead(), ref);
      REQUIRE(oracle->act(m, d, ref, a.data()) == hdc::Status::Ok);
    } else {
      demo_reference(motion, d->time + 0.02, ref);
      for (int i = 0; i < 19; ++i) a[i] = ref.q[i];
    }
    if (k == 0) out.first_targets = a;
    for (int s = 0; s < 4; ++s) {
      queue.pop_front();
      queue.push_back(a);
      for (int i = 0; i < 19; ++i) {
        const double tq = cfg.kp[i] * (queue.front()[i] - d->qpos[qa[i]]) - cfg.kd[i] * d->qvel[da[i]];
        d->ctrl[i] = std::fmax(-m->actuator_ctrlrange[2 * i + 1], std::fmin(m->actuator_ctrlrange[2 * i + 1], tq));
      }
      mj_step(m, d);
    }
    demo_reference(motion, d->time, ref);
    mj_resetData(m, refd);
    refd->qpos[2] = ref.root_pos.z();
    for (int i = 0; i < 19; ++i) refd->qpos[qa[i]] = ref.q[i];
    mj_kinematics(m, refd);
    double err = 0;
    for (int b = 1; b < m->nbody; ++b) {
      Eigen::Vector3d e;
      for (int r = 0; r < 3; ++r)
        e[r] = (d->xpos[3 * b + r] - d->xpos[3 + r]) - (refd->xpos[3 * b + r] - refd->xpos[3 + r]);
      err += e.norm() / (m->nbody - 1);
    }
    out.mean_body_err += err;
    ++n;
    out.final_height_err = std::abs(d->qpos[2] - ref.root_pos.z());
    // Fallen: pelvis low or tilted by more than ~45° (z-axis of the pelvis below cos 45°).
    if (d->qpos[2] < 0.5 || d->xmat[9 + 8] < 0.7) out.upright = false;
  }
  out.mean_body_err /= std::max(n, 1L);
  mj_deleteData(refd);
  mj_deleteData(d);
  mj_deleteModel(m);
  return out;
}

}  // namespace

TEST_CASE("oracle keeps the H1 up and on track on three demo motions", "[oracle]") {
  Oracle oracle(h1().m, OracleConfig::h1());
  // The whole-body slide/turn integrators stay at |λ| = 1 (up to finite-difference noise).
  CHECK(oracle.closed_loop_radius() < 1.0 + 1e-4);
  for (DemoMotion mo : {DemoMotion::ArmWaves, DemoMotion::KneeBends, DemoMotion::BoxingTwist}) {
    INFO(demo_motion_name(mo));
    const Outcome o = run(&oracle, Policy::Oracle, mo, 6.0, 0, 1.0);
    CHECK(o.upright);
    CHECK(o.mean_body_err < 0.015);    // measured 2–3 mm
    CHECK(o.final_height_err < 0.02);  // the feed-forward holds the pelvis at the reference height
  }
}

TEST_CASE("oracle with 60 ms latency and 20 % heavier links", "[oracle]") {
  Oracle oracle(h1().m, OracleConfig::h1());
  for (DemoMotion mo : {DemoMotion::KneeBends, DemoMotion::BoxingTwist}) {
    INFO(demo_motion_name(mo));
    const Outcome o = run(&oracle, Policy::Oracle, mo, 6.0, 12, 1.2);
    CHECK(o.upright);
    CHECK(o.mean_body_err < 0.03);
  }
}

TEST_CASE("plain PD to the reference falls (the harness detects a fall)", "[oracle]") {
  const Outcome o = run(nullptr, Policy::PlainPd, DemoMotion::ArmWaves, 6.0, 0, 1.0);
  CHECK_FALSE(o.upright);
}

TEST_CASE("oracle runs are deterministic", "[oracle]") {
  Oracle a(h1().m, OracleConfig::h1()), b(h1().m, OracleConfig::h1());
  CHECK((a.gain() - b.gain()).cwiseAbs().maxCoeff() == 0.0);
  const Outcome x = run(&a, Policy::Oracle, DemoMotion::BoxingTwist, 1.0, 6, 1.0);
  const Outcome y = run(&b, Policy::Oracle, DemoMotion::BoxingTwist, 1.0, 6, 1.0);
  CHECK(x.first_targets == y.first_targets);
  CHECK(x.mean_body_err == y.mean_body_err);
}

TEST_CASE("oracle rejects bad configuration and input", "[oracle]") {
  OracleConfig bad = OracleConfig::h1();
  bad.joint_names[3] = "left_knee";
  CHECK_THROWS_WITH(Oracle(h1().m, bad), Catch::Contains("left_knee"));
  bad = OracleConfig::h1();
  bad.kp.resize(5);
  CHECK_THROWS_AS(Oracle(h1().m, bad), hdc::Error);

  Oracle oracle(h1().m, OracleConfig::h1());
  mjData* d = mj_makeData(h1().m);
  mj_resetDataKeyframe(h1().m, d, 0);
  mj_forward(h1().m, d);
  CHECK_THROWS_WITH(oracle.reset(d, 1000), Catch::Contains("max_latency_steps"));
  oracle.reset(d);
  hdc::MotionSample ref;
  demo_reference(DemoMotion::ArmWaves, 0, ref);
  std::vector<double> a(19, 7.0);
  ref.q.resize(18);
  CHECK(oracle.act(h1().m, d, ref, a.data()) == hdc::Status::Shape);
  demo_reference(DemoMotion::ArmWaves, 0, ref);
  ref.q[4] = std::nan("");
  CHECK(oracle.act(h1().m, d, ref, a.data()) == hdc::Status::NonFinite);
  CHECK(a[0] == 7.0);  // untouched on error
  demo_reference(DemoMotion::ArmWaves, 0, ref);
  CHECK(oracle.act(h1().m, d, ref, a.data()) == hdc::Status::Ok);
  // At home the targets are the home pose plus the gravity feed-forward: the knees carry half
  // the body weight each (≈ 40 Nm of extension torque at kp 300 → target ≈ 0.13 rad straighter).
  CHECK(a[3] < 0.75);
  CHECK(a[3] > 0.55);
  mj_deleteData(d);
}
