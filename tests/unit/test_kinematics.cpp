// Forward kinematics of robots/h1 against the table of docs/robot.md "Forward kinematics and home pose".
#include <catch2/catch.hpp>
#include <cmath>

#include "../alloc_counter.h"
#include "hdc/kinematics.h"
#include "hdc/rng.h"

namespace {

const std::string kSpec = std::string(HDC_SOURCE_DIR) + "/robots/h1/h1.json";

std::shared_ptr<const hdc::RobotModel> h1() {
  static const auto model = hdc::RobotModel::load(kSpec);
  return model;
}

struct Row {
  const char* body;
  double x, y, z;
};

// §1.6, left side, relative to the pelvis origin (pelvis at 0, identity); the right side is
// the mirror y -> -y. The zero-pose entries are exact sums of the joint offsets, except the
// shoulder roll/yaw/elbow/hand rows, which the table rounds to 5 decimals.
const Row kZero[] = {
    {"pelvis", 0, 0, 0},
    {"left_hip_yaw_link", 0, 0.0875, -0.1742},
    {"left_hip_roll_link", 0.039468, 0.0875, -0.1742},
    {"left_hip_pitch_link", 0.039468, 0.20286, -0.1742},
    {"left_knee_link", 0.039468, 0.20286, -0.5742},
    {"left_ankle_link", 0.039468, 0.20286, -0.9742},
    {"torso_link", 0, 0, 0},
    {"left_shoulder_pitch_link", 0.0055, 0.15535, 0.42999},
    {"left_shoulder_roll_link", 0, 0.21353, 0.43891},
    {"left_shoulder_yaw_link", 0, 0.21353, 0.30461},
    {"left_elbow_link", 0.0185, 0.21353, 0.10661},
    {"left_hand", 0.3185, 0.21353, 0.10661},
    {"head", 0, 0, 0.75},
};
// Home pose (hip pitch −0.4, knee 0.8, ankle −0.4): only the knee and ankle rows change.
const Row kHomeChanged[] = {
    {"left_knee_link", 0.19524, 0.20286, -0.54262},
    {"left_ankle_link", 0.03947, 0.20286, -0.91105},
};

// The same positions computed in closed form from the joint table (§1.2), to full precision.
Eigen::Vector3d closed_form(const std::string& body, bool home) {
  const double c = std::cos(0.43633), s = std::sin(0.43633);
  const Eigen::Vector3d sp(0.0055, 0.15535, 0.42999);
  // shoulder roll origin = sp + Rx(25°)·(-0.0055, 0.0565, -0.0165)
  const Eigen::Vector3d sr = sp + Eigen::Vector3d(-0.0055, 0.0565 * c + 0.0165 * s, 0.0565 * s - 0.0165 * c);
  const Eigen::Vector3d hp(0.039468, 0.20286, -0.1742);
  const double th = home ? -0.4 : 0.0;  // hip pitch; knee = -2 th; ankle = th → foot stays level
  const Eigen::Vector3d knee = hp + Eigen::Vector3d(-0.4 * std::sin(th), 0, -0.4 * std::cos(th));
  // knee link orientation = Ry(th + 0.8·home) = Ry(-th) → shank offset (0,0,-0.4) rotated
  const double tk = home ? 0.4 : 0.0;
  const Eigen::Vector3d ankle = knee + Eigen::Vector3d(-0.4 * std::sin(tk), 0, -0.4 * std::cos(tk));
  if (body == "left_knee_link") return knee;
  if (body == "left_ankle_link") return ankle;
  if (body == "left_shoulder_roll_link") return sr;
  if (body == "left_shoulder_yaw_link") return sr + Eigen::Vector3d(0, 0, -0.1343);
  if (body == "left_elbow_link") return sr + Eigen::Vector3d(0.0185, 0, -0.1343 - 0.198);
  if (body == "left_hand") return sr + Eigen::Vector3d(0.0185 + 0.3, 0, -0.1343 - 0.198);
  for (const Row& r : kZero)
    if (body == r.body) return {r.x, r.y, r.z};
  FAIL("no closed form for " << body);
  return {};
}

void check_pose(bool home) {
  auto model = h1();
  hdc::Kinematics kin(model);
  const Eigen::VectorXd q = home ? model->spec().home_q() : Eigen::VectorXd::Zero(19);
  kin.forward(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(), q);
  Eigen::Matrix3Xd full(3, 23);
  kin.body_positions(hdc::BodySet::Full, full);
  int checked = 0;
  for (int b = 0; b < 23; ++b) {
    const std::string name = model->frame_name(model->body_frames(hdc::BodySet::Full)[static_cast<std::size_t>(b)]);
    const bool right = name.rfind("right_", 0) == 0;
    const std::string left = right ? "left_" + name.substr(6) : name;
    Eigen::Vector3d want = closed_form(left, home);
    if (right) want.y() = -want.y();
    INFO(name << (home ? " (home)" : " (zero)") << " got " << full.col(b).transpose() << " want " << want.transpose());
    CHECK((full.col(b) - want).cwiseAbs().maxCoeff() < 1e-6);
    // And against the printed table (5 decimals).
    const Row* row = nullptr;
    if (home)
      for (const Row& r : kHomeChanged)
        if (left == r.body) row = &r;
    if (!row)
      for (const Row& r : kZero)
        if (left == r.body) row = &r;
    REQUIRE(row);
    Eigen::Vector3d table(row->x, right ? -row->y : row->y, row->z);
    CHECK((full.col(b) - table).cwiseAbs().maxCoeff() < 6e-6);
    ++checked;
  }
  CHECK(checked == 23);
}

}  // namespace

TEST_CASE("kinematics: zero pose matches the facts table, all 23 bodies", "[kinematics]") { check_pose(false); }

TEST_CASE("kinematics: home pose matches the facts table, all 23 bodies", "[kinematics]") { check_pose(true); }

TEST_CASE("kinematics: body sets follow docs/design.md order", "[kinematics]") {
  auto m = h1();
  REQUIRE(m->num_bodies(hdc::BodySet::Full) == 23);
  REQUIRE(m->num_bodies(hdc::BodySet::ThreePoint) == 3);
  const auto& full = m->body_frames(hdc::BodySet::Full);
  CHECK(m->frame_name(full[0]) == "pelvis");
  // Bodies 1..19 are the child links of the joints, in joint order.
  for (int j = 0; j < 19; ++j) {
    const int f = full[static_cast<std::size_t>(j + 1)];
    CHECK(m->frame(f).joint == j);
  }
  CHECK(m->frame_name(full[20]) == "left_hand");
  CHECK(m->frame_name(full[21]) == "right_hand");
  CHECK(m->frame_name(full[22]) == "head");
  CHECK(m->three_point_in_full() == std::vector<int>{20, 21, 22});
  CHECK(m->frame_name(m->imu_frame()) == "torso_link");
  CHECK(m->total_mass() == Approx(51.437).margin(1e-9));
}

TEST_CASE("kinematics: whole-body COM matches the facts (V1 masses)", "[kinematics]") {
  hdc::Kinematics kin(h1());
  kin.forward(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(), Eigen::VectorXd::Zero(19));
  const Eigen::Vector3d zero = kin.center_of_mass();
  CHECK((zero - Eigen::Vector3d(0.01626, 0.00097, -0.03507)).cwiseAbs().maxCoeff() < 6e-6);
  kin.forward(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(), h1()->spec().home_q());
  const Eigen::Vector3d home = kin.center_of_mass();
  CHECK((home - Eigen::Vector3d(0.02814, 0.00097, -0.02958)).cwiseAbs().maxCoeff() < 6e-6);
}

TEST_CASE("kinematics: root pose moves every frame rigidly", "[kinematics]") {
  auto m = h1();
  hdc::Kinematics a(m), b(m);
  Eigen::VectorXd q = m->spec().home_q();
  q[13] = 0.7;
  q[10] = -0.3;
  const Eigen::Vector3d p(0.3, -1.2, 0.9);
  const Eigen::Quaterniond r = Eigen::Quaterniond(Eigen::AngleAxisd(0.8, Eigen::Vector3d(1, 2, 3).normalized()));
  a.forward(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(), q);
  b.forward(p, r, q);
  for (int f = 0; f < m->num_frames(); ++f) {
    CHECK((b.position(f) - (r * a.position(f) + p)).norm() < 1e-12);
    CHECK((b.rotation(f) - r.toRotationMatrix() * a.rotation(f)).norm() < 1e-12);
  }
}

TEST_CASE("kinematics: forward and body_positions do not allocate", "[kinematics]") {
  hdc::Kinematics kin(h1());
  const Eigen::VectorXd q = h1()->spec().home_q();
  Eigen::Matrix3Xd out(3, 23);
  double packed[9];
  hdc_test::AllocationScope scope;
  kin.forward(Eigen::Vector3d(0, 0, 0.98), Eigen::Quaterniond::Identity(), q);
  kin.body_positions(hdc::BodySet::Full, out);
  kin.body_positions(hdc::BodySet::ThreePoint, packed);
  CHECK(scope.count() == 0);
  CHECK(packed[8] == Approx(0.98 + 0.75));
}

TEST_CASE("kinematics: pelvis pose from head position + IMU orientation + q", "[kinematics]") {
  auto m = h1();
  hdc::Kinematics kin(m);
  hdc::Rng rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q(19);
    for (int j = 0; j < 19; ++j) q[j] = rng.uniform(m->spec().joints[static_cast<std::size_t>(j)].lower,
                                                     m->spec().joints[static_cast<std::size_t>(j)].upper);
    const Eigen::Vector3d p(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(0.5, 1.1));
    const Eigen::Quaterniond r =
        Eigen::Quaterniond(rng.normal(), rng.normal(), rng.normal(), rng.normal()).normalized();
    kin.forward(p, r, q);
    const int head = m->frame_index("head");
    const Eigen::Vector3d head_world = kin.position(head);
    const Eigen::Quaterniond imu_world(kin.rotation(m->imu_frame()));
    Eigen::Vector3d p_est;
    Eigen::Quaterniond r_est;
    kin.root_pose_from(head, head_world, m->imu_frame(), imu_world, q, p_est, r_est);
    CHECK((p_est - p).norm() < 1e-9);
    CHECK(std::abs(std::abs(r_est.dot(r)) - 1.0) < 1e-9);
  }
}
