// FK from the URDF (hdc::Kinematics) against MuJoCo's kinematics of robots/h1/h1.xml: the two
// files are written independently from the same facts, so this checks both.
//
// Tolerance: 1e-9 everywhere, except below the shoulder pitch links. h1.xml gives those two
// frame rotations as 6-digit quaternions (0.976296 ±0.216438, as in the facts) where the URDF has
// rpy 0.43633; that rounding alone moves the arm frames by up to 1.6e-6 (rotation) and 1.0e-6 m
// (measured; with euler="±0.43633 0 0" in h1.xml the whole tree agrees to 9e-16). The arms are
// therefore checked at 2e-6.
#include <catch2/catch.hpp>
#include <mujoco/mujoco.h>

#include <memory>
#include <string>

#include "hdc/kinematics.h"
#include "hdc/rng.h"

namespace {

const std::string kRobotDir = std::string(HDC_SOURCE_DIR) + "/robots/h1";

struct MjDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
  void operator()(mjData* d) const { mj_deleteData(d); }
};

std::unique_ptr<mjModel, MjDeleter> load_scene() {
  char err[1000] = "";
  mjModel* m = mj_loadXML((kRobotDir + "/h1.xml").c_str(), nullptr, err, sizeof err);
  INFO("MuJoCo: " << err);
  REQUIRE(m);
  return std::unique_ptr<mjModel, MjDeleter>(m);
}

}  // namespace

TEST_CASE("URDF FK equals MuJoCo body poses of h1.xml (100 random configurations)", "[sim][kinematics]") {
  auto m = load_scene();
  std::unique_ptr<mjData, MjDeleter> d(mj_makeData(m.get()));
  const auto model = hdc::RobotModel::load(kRobotDir + "/h1.json");
  hdc::Kinematics kin(model);
  const hdc::RobotSpec& spec = model->spec();

  // qpos address of each spec joint, found by name.
  std::vector<int> qadr;
  for (const auto& j : spec.joints) {
    const int id = mj_name2id(m.get(), mjOBJ_JOINT, j.name.c_str());
    INFO(j.name);
    REQUIRE(id >= 0);
    REQUIRE(m->jnt_type[id] == mjJNT_HINGE);
    qadr.push_back(m->jnt_qposadr[id]);
  }
  REQUIRE(m->jnt_type[0] == mjJNT_FREE);
  // Every URDF link is a MuJoCo body of the same name; the hands are sites; the IMU site = imu_link.
  std::vector<std::pair<int, int>> bodies, sites;
  for (int f = 0; f < model->num_links(); ++f) {
    const std::string& name = model->frame_name(f);
    if (name == "imu_link") {
      sites.emplace_back(f, mj_name2id(m.get(), mjOBJ_SITE, "imu"));
      continue;
    }
    const int id = mj_name2id(m.get(), mjOBJ_BODY, name.c_str());
    INFO(name);
    REQUIRE(id >= 0);
    bodies.emplace_back(f, id);
  }
  for (const char* hand : {"left_hand", "right_hand"}) sites.emplace_back(model->frame_index(hand), mj_name2id(m.get(), mjOBJ_SITE, hand));
  for (const auto& s : sites) REQUIRE(s.second >= 0);
  CHECK(bodies.size() == 20);

  // Frames at or below a shoulder pitch link.
  auto in_arm = [&](int f) {
    for (; f >= 0; f = model->frame(f).parent)
      if (model->frame_name(f).find("shoulder_pitch_link") != std::string::npos) return true;
    return false;
  };

  hdc::Rng rng(2024);
  Eigen::VectorXd q(spec.num_joints());
  double worst = 0;
  for (int trial = 0; trial < 100; ++trial) {
    for (int j = 0; j < spec.num_joints(); ++j)
      q[j] = rng.uniform(spec.joints[static_cast<std::size_t>(j)].lower, spec.joints[static_cast<std::size_t>(j)].upper);
    const Eigen::Vector3d p(rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(0, 2));
    const Eigen::Quaterniond r = Eigen::Quaterniond(rng.normal(), rng.normal(), rng.normal(), rng.normal()).normalized();
    mj_resetData(m.get(), d.get());
    d->qpos[0] = p.x(), d->qpos[1] = p.y(), d->qpos[2] = p.z();
    d->qpos[3] = r.w(), d->qpos[4] = r.x(), d->qpos[5] = r.y(), d->qpos[6] = r.z();
    for (int j = 0; j < spec.num_joints(); ++j) d->qpos[qadr[static_cast<std::size_t>(j)]] = q[j];
    mj_kinematics(m.get(), d.get());
    kin.forward(p, r, q);
    for (const auto& [f, id] : bodies) {
      const Eigen::Map<const Eigen::Vector3d> xpos(d->xpos + 3 * id);
      const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> xmat(d->xmat + 9 * id);
      const double ep = (kin.position(f) - xpos).cwiseAbs().maxCoeff();
      const double er = (kin.rotation(f) - xmat).cwiseAbs().maxCoeff();
      worst = std::max({worst, ep, er});
      INFO("trial " << trial << " body " << model->frame_name(f));
      const double tol = in_arm(f) ? 2e-6 : 1e-9;
      CHECK(ep < tol);
      CHECK(er < tol);
    }
    for (const auto& [f, id] : sites) {
      const Eigen::Map<const Eigen::Vector3d> xpos(d->site_xpos + 3 * id);
      const double ep = (kin.position(f) - xpos).cwiseAbs().maxCoeff();
      worst = std::max(worst, ep);
      INFO("trial " << trial << " site for " << model->frame_name(f));
      CHECK(ep < (in_arm(f) ? 2e-6 : 1e-9));
    }
  }
  WARN("largest |URDF FK - MuJoCo| over 100 configurations: " << worst);
}
