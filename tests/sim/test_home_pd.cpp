// The home pose of robots/h1 in MuJoCo under the spec's PD gains (τ = kp (home − q) − kd q̇,
// clipped to ±effort, every 5 ms sim step).
//
// Measured fact (docs/robot.md): plain PD to the home pose does NOT keep the H1 standing — the
// body pitches backwards from the first steps and the pelvis drops below 0.5 m after ≈1.4 s.
// The ankle gain (40 Nm/rad) is far below the body's toppling stiffness; standing needs balance
// feedback (the oracle's job), not a PD set-point. These tests pin down what is physically true:
// the home keyframe is a consistent standing state, PD alone falls (backwards, within 3 s), and
// with the pelvis held the PD loop keeps the joints at home for 10 s.
#include <catch2/catch.hpp>
#include <mujoco/mujoco.h>

#include <cmath>
#include <memory>
#include <string>

#include "hdc/kinematics.h"

namespace {

const std::string kRobotDir = std::string(HDC_SOURCE_DIR) + "/robots/h1";

struct Sim {
  mjModel* m = nullptr;
  mjData* d = nullptr;
  std::shared_ptr<const hdc::RobotModel> model = hdc::RobotModel::load(kRobotDir + "/h1.json");
  std::vector<int> qadr, dadr, act;

  Sim() {
    char err[1000] = "";
    m = mj_loadXML((kRobotDir + "/h1.xml").c_str(), nullptr, err, sizeof err);
    INFO("MuJoCo: " << err);
    REQUIRE(m);
    d = mj_makeData(m);
    for (const auto& j : model->spec().joints) {
      const int id = mj_name2id(m, mjOBJ_JOINT, j.name.c_str());
      const int a = mj_name2id(m, mjOBJ_ACTUATOR, j.name.c_str());
      INFO(j.name);
      REQUIRE(id >= 0);
      REQUIRE(a >= 0);
      qadr.push_back(m->jnt_qposadr[id]);
      dadr.push_back(m->jnt_dofadr[id]);
      act.push_back(a);
    }
    const int key = mj_name2id(m, mjOBJ_KEY, "home");
    REQUIRE(key >= 0);
    mj_resetDataKeyframe(m, d, key);
    mj_forward(m, d);
  }
  ~Sim() {
    mj_deleteData(d);
    mj_deleteModel(m);
  }
  double q(int j) const { return d->qpos[qadr[static_cast<std::size_t>(j)]]; }
  // One sim step of PD to the home pose.
  void pd_step() {
    for (int j = 0; j < model->num_joints(); ++j) {
      const hdc::JointSpec& js = model->spec().joints[static_cast<std::size_t>(j)];
      const double tau = js.kp * (js.home - q(j)) - js.kd * d->qvel[dadr[static_cast<std::size_t>(j)]];
      d->ctrl[act[static_cast<std::size_t>(j)]] = std::clamp(tau, -js.effort, js.effort);
    }
    mj_step(m, d);
  }
};

}  // namespace

TEST_CASE("home keyframe: soles flat on the floor, COM over the feet, masses agree", "[sim][robot]") {
  Sim s;
  // Pose of the keyframe = the spec's home pose.
  for (int j = 0; j < 19; ++j) CHECK(s.q(j) == s.model->spec().joints[static_cast<std::size_t>(j)].home);
  CHECK(s.d->qpos[2] == s.model->spec().home_root_pos.z());
  const int floor = mj_name2id(s.m, mjOBJ_GEOM, "floor");
  const int lf = mj_name2id(s.m, mjOBJ_BODY, "left_ankle_link"), rf = mj_name2id(s.m, mjOBJ_BODY, "right_ankle_link");
  int left = 0, right = 0;
  double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
  for (int i = 0; i < s.d->ncon; ++i) {
    const mjContact& c = s.d->contact[i];
    const int other = c.geom1 == floor ? c.geom2 : c.geom1;
    REQUIRE((c.geom1 == floor || c.geom2 == floor));
    const int body = s.m->geom_bodyid[other];
    CHECK((body == lf || body == rf));
    left += body == lf;
    right += body == rf;
    CHECK(c.dist < 1e-3);
    CHECK(c.dist > -2e-3);  // at most 2 mm penetration
    xmin = std::min(xmin, c.pos[0]), xmax = std::max(xmax, c.pos[0]);
    ymin = std::min(ymin, c.pos[1]), ymax = std::max(ymax, c.pos[1]);
  }
  CHECK(left >= 2);
  CHECK(right >= 2);
  // Whole-body COM from the URDF equals MuJoCo's (same V1 inertials) and lies over the feet.
  hdc::Kinematics kin(s.model);
  kin.forward(s.model->spec().home_root_pos, s.model->spec().home_root_quat, s.model->spec().home_q());
  const Eigen::Vector3d com = kin.center_of_mass();
  const Eigen::Map<const Eigen::Vector3d> mj_com(s.d->subtree_com + 3 * mj_name2id(s.m, mjOBJ_BODY, "pelvis"));
  CHECK((com - mj_com).norm() < 1e-7);  // arm frames differ by ~1e-6 (see test_fk_mujoco.cpp)
  CHECK(mj_getTotalmass(s.m) == Approx(s.model->total_mass()).epsilon(1e-12));
  INFO("support x [" << xmin << ", " << xmax << "], y [" << ymin << ", " << ymax << "], COM " << com.transpose());
  CHECK(com.x() > xmin);
  CHECK(com.x() < xmax);
  CHECK(com.y() > ymin);
  CHECK(com.y() < ymax);
}

TEST_CASE("plain PD to the home pose does not keep the H1 standing: it falls backwards", "[sim][robot]") {
  Sim s;
  double fall_time = -1;
  const int steps = static_cast<int>(std::lround(10.0 / s.m->opt.timestep));
  for (int k = 0; k < steps && fall_time < 0; ++k) {
    s.pd_step();
    if (s.d->qpos[2] < 0.5) fall_time = s.d->time;  // docs/design.md's fall rule: pelvis below 0.5 m
  }
  WARN("home pose under PD: pelvis below 0.5 m at t = " << fall_time << " s, pelvis x = " << s.d->qpos[0]);
  // Measured 1.4 s (docs/robot.md). If this ever stands, the oracle notes and docs are stale.
  REQUIRE(fall_time > 0);
  CHECK(fall_time > 0.5);
  CHECK(fall_time < 3.0);
  CHECK(s.d->qpos[0] < -0.3);  // backwards (−x: the H1 faces +x)
}

TEST_CASE("PD holds the home pose for 10 s when the pelvis is held in place", "[sim][robot]") {
  Sim s;
  std::vector<double> root(s.d->qpos, s.d->qpos + 7);
  const int steps = static_cast<int>(std::lround(10.0 / s.m->opt.timestep));
  double worst = 0;
  for (int k = 0; k < steps; ++k) {
    std::copy(root.begin(), root.end(), s.d->qpos);  // the pelvis on a stand
    std::fill(s.d->qvel, s.d->qvel + 6, 0.0);
    s.pd_step();
    if (k >= steps / 10)  // after the first second of settling
      for (int j = 0; j < 19; ++j)
        worst = std::max(worst, std::abs(s.q(j) - s.model->spec().joints[static_cast<std::size_t>(j)].home));
  }
  WARN("pelvis held: largest |q - home| over t in [1, 10] s = " << worst << " rad");
  CHECK(worst < 0.05);
}
