// MuJoCo adapter: joint/body maps, state read-out, PD with clipping, latency queue, DR applied
// to the model, determinism per seed, errors on bad scenes.
#include <catch2/catch.hpp>

#include <cmath>

#include "hdc/error.h"
#include "sim.h"
#include "sim_fixture.h"

using namespace hdc::sim;

namespace {
std::shared_ptr<const SimModel> h1_model() { return hdc_test::sim_model(); }
RobotConfig h1_config() { return RobotConfig::from_spec(hdc_test::robot()->spec()); }
Eigen::VectorXd home_q() {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(19);
  for (int leg : {0, 5}) q[leg + 2] = -0.4, q[leg + 3] = 0.8, q[leg + 4] = -0.4;
  return q;
}
}  // namespace

TEST_CASE("sim: state and full-set bodies at the home pose match the robot facts", "[sim]") {
  Sim sim(h1_model(), SimOptions{});
  REQUIRE(sim.sim_model().num_joints() == 19);
  REQUIRE(sim.sim_model().num_bodies() == 23);
  const Eigen::Vector3d root(0.3, -0.2, 0.98);
  const Eigen::Quaterniond rq(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()));
  sim.reset(root, rq, home_q());
  const auto& s = sim.state();
  CHECK((s.root_pos - root).norm() < 1e-12);
  CHECK(s.root_quat.angularDistance(rq) < 1e-9);
  CHECK((s.q - home_q()).norm() < 1e-12);
  CHECK(s.qd.norm() == 0.0);
  CHECK(s.imu_quat.angularDistance(rq) < 1e-9);  // torso_joint = 0: torso frame = pelvis frame
  CHECK(s.imu_gyro.norm() < 1e-12);
  // Body positions relative to the pelvis, in the pelvis frame (docs/robot.md "Forward kinematics and home pose").
  const auto& b = sim.body_positions();
  const auto local = [&](int i) -> Eigen::Vector3d { return rq.inverse() * (b.col(i) - root); };
  CHECK(local(0).norm() < 1e-12);
  CHECK((local(4) - Eigen::Vector3d(0.19524, 0.20286, -0.54262)).norm() < 1e-4);   // left_knee_link
  CHECK((local(5) - Eigen::Vector3d(0.03947, 0.20286, -0.91105)).norm() < 1e-4);   // left_ankle_link
  CHECK((local(20) - Eigen::Vector3d(0.3185, 0.21353, 0.10661)).norm() < 1e-4);    // left_hand
  CHECK((local(21) - Eigen::Vector3d(0.3185, -0.21353, 0.10661)).norm() < 1e-4);   // right_hand
  CHECK((local(22) - Eigen::Vector3d(0, 0, 0.75)).norm() < 1e-12);                 // head
}

TEST_CASE("sim: PD torques follow kp (a - q) - kd qd and clip to the effort limit", "[sim]") {
  Sim sim(h1_model(), SimOptions{});
  sim.reset(Eigen::Vector3d(0, 0, 0.98), Eigen::Quaterniond::Identity(), home_q());
  Eigen::VectorXd a = home_q();
  a[14] += 1.0;   // left elbow: kp 100 × 1 rad = 100 Nm > 18 Nm limit
  a[10] += 0.01;  // torso: 300 × 0.01 = 3 Nm, far from the limit
  sim.set_targets(a);
  sim.step();
  CHECK(sim.last_torque()[14] == Approx(18.0));
  // The last sim step's torque is the PD law on the state before that step.
  const double tau_torso = sim.last_torque()[10];
  CHECK(std::abs(tau_torso) < 3.0 + 1e-9);
  CHECK(tau_torso > 0.0);
  CHECK(sim.tick() == 1);
  CHECK(sim.time() == Approx(0.02));
  CHECK_THROWS_AS(sim.set_targets(Eigen::VectorXd::Zero(3)), hdc::Error);
  Eigen::VectorXd nan = a;
  nan[0] = std::nan("");
  CHECK_THROWS_AS(sim.set_targets(nan), hdc::Error);
}

TEST_CASE("sim: targets act after the sampled latency", "[sim]") {
  SimOptions o;
  o.dr = DrRanges::eval();
  // Only latency: fixed 20 ms = 4 sim steps = one control period; everything else nominal.
  o.dr.friction_lo = o.dr.friction_hi = 1.0;
  o.dr.com_offset = 0.0;
  o.dr.mass_lo = o.dr.mass_hi = 1.0;
  o.dr.gain_lo = o.dr.gain_hi = 1.0;
  o.dr.torque_noise = 0.0;
  o.dr.latency_lo_s = o.dr.latency_hi_s = 0.02;
  Sim sim(h1_model(), o);
  sim.reset(Eigen::Vector3d(0, 0, 0.98), Eigen::Quaterniond::Identity(), home_q());
  REQUIRE(sim.dr().latency_steps == 4);
  Eigen::VectorXd a = home_q();
  a[11] += 0.2;
  sim.set_targets(a);
  sim.step();  // sim steps 0..3 still apply the reset pose
  CHECK((sim.applied_target() - home_q()).norm() == 0.0);
  sim.step();  // step 4 applies the command of step 0
  CHECK((sim.applied_target() - a).norm() == 0.0);
}

TEST_CASE("sim: DR is applied to the robot's own model copy", "[sim][dr]") {
  Sim sim(h1_model(), SimOptions::for_env(Env::Dr, 5));
  sim.reset(Eigen::Vector3d(0, 0, 0.98), Eigen::Quaterniond::Identity(), home_q());
  const mjModel* base = h1_model()->model();
  const mjModel* m = sim.model();
  const DrSample dr = sim.dr();  // a copy: the next reset overwrites the sample
  const int pelvis = h1_model()->root_body_id();
  CHECK(m->body_mass[pelvis] == Approx(base->body_mass[pelvis] * dr.mass_scale[0]));
  for (int i = 0; i < 3; ++i) CHECK(m->body_ipos[3 * pelvis + i] == Approx(base->body_ipos[3 * pelvis + i] + dr.com_offset[i]));
  CHECK(m->geom_friction[0] == Approx(base->geom_friction[0] * dr.friction_scale));
  CHECK(sim.kp()[3] == Approx(300.0 * dr.kp_scale[3]));
  CHECK(dr.latency_steps >= 6);
  // A new episode draws a new sample and restores the nominal model first.
  sim.reset(Eigen::Vector3d(0, 0, 0.98), Eigen::Quaterniond::Identity(), home_q(), {}, 1);
  CHECK(sim.dr().friction_scale != dr.friction_scale);
  CHECK(m->body_mass[pelvis] == Approx(base->body_mass[pelvis] * sim.dr().mass_scale[0]));
}

TEST_CASE("sim: identical runs for the same seed, different for another", "[sim][dr]") {
  const auto run = [](uint64_t seed) {
    Sim sim(h1_model(), SimOptions::for_env(Env::Dr, seed));
    sim.reset(Eigen::Vector3d(0, 0, 0.98), Eigen::Quaterniond::Identity(), home_q(), {}, 3);
    Eigen::VectorXd a = home_q();
    for (int k = 0; k < 40; ++k) {
      a[11] = 0.5 * std::sin(0.2 * k);
      a[15] = -0.5 * std::sin(0.2 * k);
      sim.set_targets(a);
      sim.step();
    }
    Eigen::VectorXd out(19 + 3 + 23 * 3);
    out << sim.state().q, sim.state().root_pos, sim.body_positions().reshaped();
    return out;
  };
  const Eigen::VectorXd a = run(11), b = run(11), c = run(12);
  CHECK(a.allFinite());
  CHECK((a - b).norm() == 0.0);
  CHECK((a - c).norm() > 1e-6);
}

TEST_CASE("sim: bad scene files and missing joints are named", "[sim]") {
  CHECK_THROWS_WITH(SimModel("/nonexistent/h1.xml", h1_config()), Catch::Contains("/nonexistent/h1.xml"));
  RobotConfig bad = h1_config();
  bad.joint_names[3] = "left_knee_jiont";
  CHECK_THROWS_WITH(SimModel(default_scene_path(), bad), Catch::Contains("left_knee_jiont"));
  bad = h1_config();
  bad.kp.resize(3);
  CHECK_THROWS_AS(SimModel(default_scene_path(), bad), hdc::Error);
}

TEST_CASE("sim: rough terrain adds a seeded heightfield", "[sim]") {
  auto rough = std::make_shared<const SimModel>(default_scene_path(), h1_config(), Terrain::Rough);
  REQUIRE(rough->terrain_hfield() >= 0);
  SimOptions o = SimOptions::for_env(Env::Dr, 2);
  o.dr.terrain = Terrain::Rough;
  Sim a(rough, o), b(rough, o);
  const mjModel* m = a.model();
  const int h = rough->terrain_hfield();
  const int n = m->hfield_nrow[h] * m->hfield_ncol[h];
  float lo = 1, hi = -1;
  for (int i = 0; i < n; ++i) {
    lo = std::min(lo, m->hfield_data[m->hfield_adr[h] + i]);
    hi = std::max(hi, m->hfield_data[m->hfield_adr[h] + i]);
    REQUIRE(m->hfield_data[m->hfield_adr[h] + i] == b.model()->hfield_data[m->hfield_adr[h] + i]);
  }
  CHECK(lo >= 0.0f);
  CHECK(hi <= static_cast<float>(o.dr.rough_height) + 1e-6f);
  CHECK(hi - lo > 0.005f);
  // Rough settings need the heightfield model.
  CHECK_THROWS_WITH(Sim(h1_model(), o), Catch::Contains("Terrain::Rough"));
}
