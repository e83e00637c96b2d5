// demo_references.cpp — see demo_references.h.
#include "demo_references.h"

#include <algorithm>
#include <cmath>

#include "hdc/error.h"
#include "hdc/kinematics.h"

namespace hdc::sim {

const char* demo_motion_name(DemoMotion m) noexcept {
  switch (m) {
    case DemoMotion::ArmWaves: return "arm_waves";
    case DemoMotion::KneeBends: return "knee_bends";
    case DemoMotion::BoxingTwist: return "boxing_twist";
  }
  return "?";
}

namespace {
constexpr double kPi = 3.14159265358979323846;

// The distance from a joint to its parent joint in the URDF: |origin| of the link it moves.
double link_length(const RobotModel& model, int joint) {
  for (int f = 0; f < model.num_links(); ++f)
    if (model.frame(f).joint == joint) return model.frame(f).origin.norm();
  throw Error(Status::Internal, "demo references: no URDF link for joint " + std::to_string(joint));
}
}  // namespace

DemoReferences::DemoReferences(const RobotSpec& spec) : home_q_(spec.home_q()) {
  const auto find = [&](const std::string& name) {
    const int i = spec.joint_index(name);
    if (i < 0)
      throw Error(Status::InvalidArgument, "demo references: robot spec '" + spec.source + "' has no joint '" + name + "'");
    return i;
  };
  torso_ = find("torso_joint");
  const char* side[2] = {"left", "right"};
  for (int s = 0; s < 2; ++s) {
    const std::string p = side[s];
    shoulder_pitch_[s] = find(p + "_shoulder_pitch_joint");
    shoulder_roll_[s] = find(p + "_shoulder_roll_joint");
    elbow_[s] = find(p + "_elbow_joint");
    hip_pitch_[s] = find(p + "_hip_pitch_joint");
    knee_[s] = find(p + "_knee_joint");
    ankle_[s] = find(p + "_ankle_joint");
  }
  // Thigh (hip pitch → knee) and shin (knee → ankle) of the left leg, from the URDF: the
  // pelvis-height approximation of the knee-bend drop.
  const RobotModel model(spec);
  leg_length_ = link_length(model, knee_[0]) + link_length(model, ankle_[0]);
  home_z_ = spec.home_root_pos.z();
  home_bend_ = -home_q_[hip_pitch_[0]];  // home: hip pitch = ankle = −bend, knee = 2·bend
  qp_.resize(home_q_.size());
  qm_.resize(home_q_.size());
}

// Joint angles and pelvis height at time t; ramp() fades the motion in over the first second.
void DemoReferences::pose(DemoMotion m, double t, double* q, double& z) const {
  const double ramp = t < 1.0 ? 0.5 - 0.5 * std::cos(kPi * t) : 1.0;
  for (Eigen::Index i = 0; i < home_q_.size(); ++i) q[i] = home_q_[i];
  double bend = home_bend_;  // hip pitch = ankle = −bend, knee = 2·bend keeps the sole flat under the hip
  const double w = 2 * kPi;
  const int lsp = shoulder_pitch_[0], lsr = shoulder_roll_[0], le = elbow_[0];
  const int rsp = shoulder_pitch_[1], rsr = shoulder_roll_[1], re = elbow_[1];
  switch (m) {
    case DemoMotion::ArmWaves:
      q[lsp] = ramp * (-0.6 + 0.6 * std::sin(w * 0.5 * t));           // left shoulder pitch
      q[lsr] = ramp * (0.8 + 0.5 * std::sin(w * 0.7 * t));            // left shoulder roll (out)
      q[le] = ramp * (1.2 + 0.4 * std::sin(w * 1.0 * t));             // left elbow
      q[rsp] = ramp * (-0.4 + 0.5 * std::sin(w * 0.5 * t + 1.0));
      q[rsr] = ramp * (-0.6 - 0.4 * std::sin(w * 0.6 * t));
      q[re] = ramp * (1.0 + 0.5 * std::sin(w * 0.9 * t + 0.5));
      break;
    case DemoMotion::KneeBends:
      bend = home_bend_ + ramp * 0.25 * (1 - std::cos(w * 0.3 * t));  // up to 0.9 rad hip flexion
      q[lsp] = ramp * -2.6;                                           // left arm overhead
      q[le] = ramp * 0.5;
      q[rsp] = ramp * (-0.5 + 0.3 * std::sin(w * 0.4 * t));
      q[re] = ramp * 1.2;
      break;
    case DemoMotion::BoxingTwist: {
      const double ph = std::sin(w * 0.8 * t);
      q[torso_] = ramp * 0.4 * std::sin(w * 0.4 * t);                 // torso twist
      q[lsp] = ramp * (-0.9 - 0.5 * ph);
      q[lsr] = ramp * 0.3;
      q[le] = ramp * (1.4 + 0.9 * ph);                                // left jab: elbow extends
      q[rsp] = ramp * (-0.9 + 0.5 * ph);
      q[rsr] = ramp * -0.3;
      q[re] = ramp * (1.4 - 0.9 * ph);
      break;
    }
  }
  for (int leg = 0; leg < 2; ++leg) {
    q[hip_pitch_[leg]] = -bend;
    q[knee_[leg]] = 2 * bend;
    q[ankle_[leg]] = -bend;
  }
  z = home_z_ - leg_length_ * (std::cos(home_bend_) - std::cos(bend));
}

void DemoReferences::sample(DemoMotion m, double t, MotionSample& ref) {
  const Eigen::Index n = home_q_.size();
  ref.q.resize(n);
  ref.qd.resize(n);
  double z, zp, zm;
  const double h = 1e-4;
  pose(m, t, ref.q.data(), z);
  pose(m, t + h, qp_.data(), zp);
  pose(m, std::max(t - h, 0.0), qm_.data(), zm);
  const double span = t + h - std::max(t - h, 0.0);
  for (Eigen::Index i = 0; i < n; ++i) ref.qd[i] = (qp_[i] - qm_[i]) / span;
  // The home pelvis sits above the soles at x = 0; the sole under the hip stays put.
  ref.root_pos = Eigen::Vector3d(0, 0, z);
  ref.root_quat = Eigen::Quaterniond::Identity();
  ref.root_lin_vel = Eigen::Vector3d(0, 0, (zp - zm) / span);
  ref.root_ang_vel.setZero();
  ref.time = t;
}

MotionClip DemoReferences::clip(DemoMotion m, double seconds, double fps) {
  MotionClip c;
  c.fps = fps;
  const int n = static_cast<int>(std::floor(seconds * fps)) + 1;
  c.q.resize(num_joints(), n);
  MotionSample s;
  for (int i = 0; i < n; ++i) {
    sample(m, i / fps, s);
    c.root_pos.push_back(s.root_pos);
    c.root_quat.push_back(s.root_quat);
    c.q.col(i) = s.q;
  }
  return c;
}

}  // namespace hdc::sim
