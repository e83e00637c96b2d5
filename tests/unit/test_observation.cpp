// Observation layout (docs/design.md): dimensions, s_t terms, grouping of g_t by quantity, heading
// from the pelvis, invariance to turning robot and reference together about z, the 3-point goal
// = the matching slice of the full goal; the layout table and its JSON (the observation-noise
// injector, hdc::sim, is tested in tests/sim/test_obs_noise.cpp).
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "../alloc_counter.h"
#include "hdc/observation.h"
#include "hdc/rng.h"

namespace {

std::shared_ptr<const hdc::RobotModel> h1() {
  static const auto model = hdc::RobotModel::load(std::string(HDC_SOURCE_DIR) + "/robots/h1/h1.json");
  return model;
}

// A non-trivial robot state: random joints, pelvis yawed / tilted, IMU = FK of the torso.
hdc::RobotState random_state(hdc::Rng& rng) {
  const auto& spec = h1()->spec();
  hdc::RobotState s(19);
  for (int j = 0; j < 19; ++j) {
    s.q[j] = rng.uniform(spec.joints[static_cast<std::size_t>(j)].lower, spec.joints[static_cast<std::size_t>(j)].upper);
    s.qd[j] = rng.uniform(-2, 2);
  }
  s.root_pos = Eigen::Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0.8, 1.0));
  s.root_quat = Eigen::AngleAxisd(rng.uniform(-3, 3), Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(rng.uniform(-0.2, 0.2), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rng.uniform(-0.2, 0.2), Eigen::Vector3d::UnitX());
  hdc::Kinematics kin(h1());
  kin.forward(s.root_pos, s.root_quat, s.q);
  s.imu_quat = Eigen::Quaterniond(kin.rotation(h1()->imu_frame()));
  s.imu_gyro = Eigen::Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
  return s;
}

hdc::MotionSample random_reference(hdc::Rng& rng) {
  hdc::MotionSample r;
  r.body_pos.resize(3, 23);
  r.body_vel.resize(3, 23);
  for (int b = 0; b < 23; ++b)
    for (int k = 0; k < 3; ++k) {
      r.body_pos(k, b) = rng.uniform(-1.5, 1.5);
      r.body_vel(k, b) = rng.uniform(-1, 1);
    }
  return r;
}

Eigen::Matrix3d rz(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

}  // namespace

TEST_CASE("observation: dimensions and term offsets", "[observation]") {
  hdc::ObservationBuilder three(h1(), hdc::BodySet::ThreePoint), full(h1(), hdc::BodySet::Full);
  CHECK(three.dim() == 71);
  CHECK(full.dim() == 251);
  const hdc::ObservationLayout& l = three.layout();
  CHECK(l.dof_pos == 0);
  CHECK(l.dof_vel == 19);
  CHECK(l.ang_vel == 38);
  CHECK(l.gravity == 41);
  CHECK(l.state_dim == 44);
  CHECK(l.goal_pos_diff == 44);
  CHECK(l.goal_ref_pos == 53);
  CHECK(l.goal_ref_vel == 62);
  CHECK(full.layout().goal_ref_pos == 44 + 69);
  CHECK(full.layout().goal_dim == 207);
}

TEST_CASE("observation: the layout table gives every term's offset and size", "[observation]") {
  using T = hdc::ObservationTerm;
  const auto idx = [](T t) { return static_cast<std::size_t>(t); };
  const hdc::ObservationLayout l = hdc::ObservationLayout::make(19, 23, {true, true});
  CHECK(l.dim == 271);
  int at = 0;
  for (std::size_t i = 0; i < hdc::kObservationTerms.size(); ++i) {
    INFO(hdc::kObservationTerms[i].name);
    CHECK(l.offset[i] == at);  // the terms in table order, back to back
    CHECK(l.size[i] == hdc::kObservationTerms[i].size(19, 23));
    at += l.size[i];
  }
  CHECK(at == l.dim);
  CHECK(l.size[idx(T::DofPos)] == 19);
  CHECK(l.size[idx(T::AngVel)] == 3);
  CHECK(l.size[idx(T::GoalRefVel)] == 69);
  CHECK(l.size[idx(T::Latency)] == 1);
  CHECK(l.size[idx(T::PrevAction)] == 19);
  CHECK(l.latency == l.offset[idx(T::Latency)]);
  CHECK(l.prev_action == 252);
  // A robot with another joint count and goal set: the same table.
  const hdc::ObservationLayout o = hdc::ObservationLayout::make(7, 2, {false, true});
  CHECK(o.state_dim == 2 * 7 + 6);
  CHECK(o.goal_dim == 18);
  CHECK(o.latency == -1);
  CHECK(o.offset[idx(T::Latency)] == -1);
  CHECK(o.size[idx(T::Latency)] == 0);
  CHECK(o.prev_action == 38);
  CHECK(o.dim == 45);
  CHECK(hdc::ObservationLayout::make(19, 3, {false, true}).dim == 90);
}

TEST_CASE("observation: the layout JSON is the table", "[observation]") {
  const std::string j = hdc::observation_layout_json();
  CHECK(j.back() == '\n');
  std::size_t at = 0;
  for (const hdc::ObservationTermSpec& t : hdc::kObservationTerms) {  // every term, in order
    const std::size_t k = j.find("\"name\": \"" + std::string(t.name) + "\"", at);
    INFO(t.name);
    REQUIRE(k != std::string::npos);
    at = k;
  }
  CHECK(j.find("\"goal\": 0.05") != std::string::npos);
  CHECK(j.find("\"ang_vel\": 0.5") != std::string::npos);
}

TEST_CASE("observation: s_t and g_t terms, grouped by quantity, heading from the pelvis", "[observation]") {
  hdc::Rng rng(11);
  for (int trial = 0; trial < 10; ++trial) {
    const hdc::RobotState s = random_state(rng);
    const hdc::MotionSample ref = random_reference(rng);
    hdc::ObservationBuilder b(h1(), hdc::BodySet::Full);
    std::vector<float> o(static_cast<std::size_t>(b.dim()));
    REQUIRE(b.build(s, ref, o.data()) == hdc::Status::Ok);
    for (int j = 0; j < 19; ++j) {
      CHECK(o[static_cast<std::size_t>(j)] == static_cast<float>(s.q[j]));
      CHECK(o[static_cast<std::size_t>(19 + j)] == static_cast<float>(s.qd[j]));
    }
    const Eigen::Vector3d g = s.imu_quat.toRotationMatrix().transpose() * Eigen::Vector3d(0, 0, -1);
    for (int k = 0; k < 3; ++k) {
      CHECK(o[static_cast<std::size_t>(38 + k)] == static_cast<float>(s.imu_gyro[k]));
      CHECK(o[static_cast<std::size_t>(41 + k)] == Approx(g[k]).margin(1e-6));
    }
    // Reference: heading = yaw of the pelvis x axis, robot bodies by FK.
    const Eigen::Matrix3d r = s.root_quat.toRotationMatrix();
    const Eigen::Matrix3d h_inv = rz(-std::atan2(r(1, 0), r(0, 0)));
    hdc::Kinematics kin(h1());
    kin.forward(s.root_pos, s.root_quat, s.q);
    Eigen::Matrix3Xd p(3, 23);
    kin.body_positions(hdc::BodySet::Full, p);
    for (int j = 0; j < 23; ++j) {
      const Eigen::Vector3d d = h_inv * (ref.body_pos.col(j) - p.col(j));
      const Eigen::Vector3d rr = h_inv * (ref.body_pos.col(j) - s.root_pos);
      const Eigen::Vector3d u = h_inv * ref.body_vel.col(j);
      for (int k = 0; k < 3; ++k) {
        CHECK(o[static_cast<std::size_t>(44 + 3 * j + k)] == Approx(d[k]).margin(1e-6));
        CHECK(o[static_cast<std::size_t>(44 + 69 + 3 * j + k)] == Approx(rr[k]).margin(1e-6));
        CHECK(o[static_cast<std::size_t>(44 + 138 + 3 * j + k)] == Approx(u[k]).margin(1e-6));
      }
    }
    CHECK((b.robot_body_positions() - p).norm() < 1e-12);
  }
}

TEST_CASE("observation: gravity and heading for known poses", "[observation]") {
  hdc::ObservationBuilder b(h1(), hdc::BodySet::ThreePoint);
  hdc::RobotState s(19);
  Eigen::Matrix3Xd ref = Eigen::Matrix3Xd::Zero(3, 3), vel = Eigen::Matrix3Xd::Zero(3, 3);
  vel.col(0) = Eigen::Vector3d(1, 0, 0);  // left hand reference moves along world +x
  std::vector<float> o(71);
  // IMU pitched forward by 0.3 rad: gravity in its frame = (−sin 0.3... ) = Ryᵀ(0,0,−1).
  s.imu_quat = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY());
  // Pelvis yawed by +90°: world +x is the robot's −y in the heading frame.
  s.root_quat = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ());
  REQUIRE(b.build(s, ref, vel, o.data()) == hdc::Status::Ok);
  CHECK(o[41] == Approx(std::sin(0.3)).margin(1e-7));
  CHECK(o[42] == Approx(0.0).margin(1e-7));
  CHECK(o[43] == Approx(-std::cos(0.3)).margin(1e-7));
  CHECK(o[62] == Approx(0.0).margin(1e-7));
  CHECK(o[63] == Approx(-1.0).margin(1e-7));
  // Turning the torso (not the pelvis) leaves the heading alone.
  s.q[10] = 1.0;
  REQUIRE(b.build(s, ref, vel, o.data()) == hdc::Status::Ok);
  CHECK(o[63] == Approx(-1.0).margin(1e-7));
  // Pitching the pelvis does not change the heading either (yaw-only).
  s.root_quat = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY());
  REQUIRE(b.build(s, ref, vel, o.data()) == hdc::Status::Ok);
  CHECK(o[63] == Approx(-1.0).margin(1e-7));
}

TEST_CASE("observation: turning robot and reference together about z leaves o_t unchanged", "[observation]") {
  hdc::Rng rng(5);
  hdc::ObservationBuilder b(h1(), hdc::BodySet::Full);
  for (int trial = 0; trial < 10; ++trial) {
    hdc::RobotState s = random_state(rng);
    hdc::MotionSample ref = random_reference(rng);
    std::vector<float> o1(251), o2(251);
    REQUIRE(b.build(s, ref, o1.data()) == hdc::Status::Ok);
    const double a = rng.uniform(-M_PI, M_PI);
    const Eigen::Vector3d shift(rng.uniform(-3, 3), rng.uniform(-3, 3), 0.0);
    const Eigen::Matrix3d t = rz(a);
    s.root_pos = t * s.root_pos + shift;
    s.root_quat = Eigen::Quaterniond(t) * s.root_quat;
    s.imu_quat = Eigen::Quaterniond(t) * s.imu_quat;  // the gyro is in the IMU's own frame: unchanged
    ref.body_pos = (t * ref.body_pos).colwise() + shift;
    ref.body_vel = t * ref.body_vel;
    REQUIRE(b.build(s, ref, o2.data()) == hdc::Status::Ok);
    double worst = 0;
    for (int i = 0; i < 251; ++i) worst = std::max(worst, static_cast<double>(std::abs(o1[static_cast<std::size_t>(i)] - o2[static_cast<std::size_t>(i)])));
    CHECK(worst < 2e-5);
  }
}

TEST_CASE("observation: the 3-point goal is the matching slice of the full goal", "[observation]") {
  hdc::Rng rng(9);
  hdc::ObservationBuilder full(h1(), hdc::BodySet::Full), three(h1(), hdc::BodySet::ThreePoint);
  const hdc::RobotState s = random_state(rng);
  const hdc::MotionSample ref = random_reference(rng);
  std::vector<float> of(251), o3(71);
  REQUIRE(full.build(s, ref, of.data()) == hdc::Status::Ok);
  REQUIRE(three.build(s, ref, o3.data()) == hdc::Status::Ok);
  for (int i = 0; i < 44; ++i) CHECK(o3[static_cast<std::size_t>(i)] == of[static_cast<std::size_t>(i)]);
  const auto& in_full = h1()->three_point_in_full();
  for (int group = 0; group < 3; ++group)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k)
        CHECK(o3[static_cast<std::size_t>(44 + 9 * group + 3 * j + k)] ==
              of[static_cast<std::size_t>(44 + 69 * group + 3 * in_full[static_cast<std::size_t>(j)] + k)]);
}

TEST_CASE("observation: build checks shapes and finiteness and does not allocate", "[observation]") {
  hdc::Rng rng(3);
  hdc::ObservationBuilder b(h1(), hdc::BodySet::ThreePoint);
  hdc::RobotState s = random_state(rng);
  const hdc::MotionSample ref = random_reference(rng);
  std::vector<float> o(71);
  {
    hdc_test::AllocationScope scope;
    CHECK(b.build(s, ref, o.data()) == hdc::Status::Ok);
    CHECK(scope.count() == 0);
  }
  Eigen::Matrix3Xd two(3, 2);
  CHECK(b.build(s, two, two, o.data()) == hdc::Status::Shape);
  CHECK(b.build(s, ref, nullptr) == hdc::Status::Shape);
  s.qd[4] = std::nan("");
  CHECK(b.build(s, ref, o.data()) == hdc::Status::NonFinite);
  s.qd.resize(18);
  CHECK(b.build(s, ref, o.data()) == hdc::Status::Shape);
}

TEST_CASE("observation: the optional latency term is one last value, set once", "[observation]") {
  hdc::Rng rng(5);
  hdc::ObservationBuilder plain(h1(), hdc::BodySet::Full), lat(h1(), hdc::BodySet::Full, {true, false});
  CHECK_FALSE(plain.has_latency_term());
  CHECK(plain.layout().latency == -1);
  CHECK(plain.set_latency(0.05) == hdc::Status::State);
  REQUIRE(lat.has_latency_term());
  CHECK(lat.dim() == 252);
  CHECK(lat.layout().latency == 251);
  CHECK(hdc::ObservationLayout::make(19, 3, {true, false}).dim == 72);
  CHECK(lat.latency() == 0.0);
  CHECK(lat.set_latency(-0.01) == hdc::Status::InvalidArgument);
  CHECK(lat.set_latency(std::nan("")) == hdc::Status::InvalidArgument);
  CHECK(lat.latency() == 0.0);  // a rejected value changes nothing
  REQUIRE(lat.set_latency(0.06) == hdc::Status::Ok);
  const hdc::RobotState s = random_state(rng);
  const hdc::MotionSample ref = random_reference(rng);
  std::vector<float> a(251), b(252);
  REQUIRE(plain.build(s, ref, a.data()) == hdc::Status::Ok);
  {
    hdc_test::AllocationScope scope;
    REQUIRE(lat.build(s, ref, b.data()) == hdc::Status::Ok);
    CHECK(scope.count() == 0);
  }
  CHECK(std::vector<float>(b.begin(), b.begin() + 251) == a);  // the docs/design.md terms are unchanged
  CHECK(b[251] == 0.06f);
}
