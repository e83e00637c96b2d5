// demo_references.cpp — see demo_references.h.
#include "demo_references.h"

#include <algorithm>
#include <cmath>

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
constexpr double kThigh = 0.4, kShin = 0.4, kHomeZ = 0.98, kHomeBend = 0.4;

// Joint angles and pelvis height at time t; ramp() fades the motion in over the first second.
void pose(DemoMotion m, double t, double* q, double& z) {
  const double ramp = t < 1.0 ? 0.5 - 0.5 * std::cos(kPi * t) : 1.0;
  for (int i = 0; i < 19; ++i) q[i] = 0;
  double bend = kHomeBend;  // hip pitch = ankle = −bend, knee = 2·bend keeps the sole flat under the hip
  const double w = 2 * kPi;
  switch (m) {
    case DemoMotion::ArmWaves:
      q[11] = ramp * (-0.6 + 0.6 * std::sin(w * 0.5 * t));           // left shoulder pitch
      q[12] = ramp * (0.8 + 0.5 * std::sin(w * 0.7 * t));            // left shoulder roll (out)
      q[14] = ramp * (1.2 + 0.4 * std::sin(w * 1.0 * t));            // left elbow
      q[15] = ramp * (-0.4 + 0.5 * std::sin(w * 0.5 * t + 1.0));
      q[16] = ramp * (-0.6 - 0.4 * std::sin(w * 0.6 * t));
      q[18] = ramp * (1.0 + 0.5 * std::sin(w * 0.9 * t + 0.5));
      break;
    case DemoMotion::KneeBends:
      bend = kHomeBend + ramp * 0.25 * (1 - std::cos(w * 0.3 * t));  // up to 0.9 rad hip flexion
      q[11] = ramp * -2.6;                                           // left arm overhead
      q[14] = ramp * 0.5;
      q[15] = ramp * (-0.5 + 0.3 * std::sin(w * 0.4 * t));
      q[18] = ramp * 1.2;
      break;
    case DemoMotion::BoxingTwist: {
      const double ph = std::sin(w * 0.8 * t);
      q[10] = ramp * 0.4 * std::sin(w * 0.4 * t);                    // torso twist
      q[11] = ramp * (-0.9 - 0.5 * ph);
      q[12] = ramp * 0.3;
      q[14] = ramp * (1.4 + 0.9 * ph);                               // left jab: elbow extends
      q[15] = ramp * (-0.9 + 0.5 * ph);
      q[16] = ramp * -0.3;
      q[18] = ramp * (1.4 - 0.9 * ph);
      break;
    }
  }
  for (int leg = 0; leg < 2; ++leg) {
    q[5 * leg + 2] = -bend;
    q[5 * leg + 3] = 2 * bend;
    q[5 * leg + 4] = -bend;
  }
  z = kHomeZ - (kThigh + kShin) * (std::cos(kHomeBend) - std::cos(bend));
}
}  // namespace

void demo_reference(DemoMotion m, double t, MotionSample& ref) {
  ref.q.resize(19);
  ref.qd.resize(19);
  double q[19], qp[19], qm[19], z, zp, zm;
  const double h = 1e-4;
  pose(m, t, q, z);
  pose(m, t + h, qp, zp);
  pose(m, std::max(t - h, 0.0), qm, zm);
  const double span = t + h - std::max(t - h, 0.0);
  for (int i = 0; i < 19; ++i) {
    ref.q[i] = q[i];
    ref.qd[i] = (qp[i] - qm[i]) / span;
  }
  // The home pelvis sits above the soles at x = 0; the sole under the hip stays put.
  ref.root_pos = Eigen::Vector3d(0, 0, z);
  ref.root_quat = Eigen::Quaterniond::Identity();
  ref.root_lin_vel = Eigen::Vector3d(0, 0, (zp - zm) / span);
  ref.root_ang_vel.setZero();
  ref.time = t;
}

MotionClip demo_clip(DemoMotion m, double seconds, double fps) {
  MotionClip c;
  c.fps = fps;
  const int n = static_cast<int>(std::floor(seconds * fps)) + 1;
  c.q.resize(19, n);
  MotionSample s;
  for (int i = 0; i < n; ++i) {
    demo_reference(m, i / fps, s);
    c.root_pos.push_back(s.root_pos);
    c.root_quat.push_back(s.root_quat);
    c.q.col(i) = s.q;
  }
  return c;
}

}  // namespace hdc::sim
