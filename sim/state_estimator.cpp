// state_estimator.cpp — see state_estimator.h.
#include "state_estimator.h"

#include <cmath>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

namespace hdc::sim {

void SensorReading::read(const RobotState& s) noexcept {
  q = s.q;
  qd = s.qd;
  gyro = s.imu_gyro;
  gravity = s.imu_quat.normalized().conjugate() * Eigen::Vector3d(0, 0, -1);
}

void SensorNoise::apply(SensorReading& r, Rng& rng) const noexcept {
  if (!(level > 0)) return;
  auto add = [&](auto& v, double scale) {
    const double s = scale * level;
    for (Eigen::Index i = 0; i < v.size(); ++i) v[i] += rng.uniform(-1.0, 1.0) * s;
  };
  add(r.q, scales.dof_pos);
  add(r.qd, scales.dof_vel);
  add(r.gyro, scales.ang_vel);
  add(r.gravity, scales.gravity);
}

void EstimatorOptions::validate() const {
  auto need = [](double v, const char* name) {
    if (!(v >= 0) || !std::isfinite(v))
      throw Error(Status::InvalidArgument, std::string("EstimatorOptions: ") + name + " must be finite and >= 0");
  };
  need(level, "level");
  for (const auto& [name, member] : kObservationNoiseTerms) need(scales.*member, name);
  need(q_floor, "q_floor");
  need(qd_floor, "qd_floor");
  need(gyro_floor, "gyro_floor");
  need(gravity_floor, "gravity_floor");
  need(joint_pos_std, "joint_pos_std");
  need(joint_vel_std, "joint_vel_std");
  need(root_pos_std, "root_pos_std");
  need(root_vel_std, "root_vel_std");
  need(input_std, "input_std");
  need(disturbance_std, "disturbance_std");
  if (!(q_floor > 0 && qd_floor > 0 && gyro_floor > 0 && gravity_floor > 0))
    throw Error(Status::InvalidArgument, "EstimatorOptions: the sensor floors must be > 0 (R must be positive definite)");
}

StateEstimator::StateEstimator(const mjModel* m, const mjData* home, const Eigen::MatrixXd& A,
                               const Eigen::MatrixXd& B, const Eigen::MatrixXd& G, const EstimatorModel& where,
                               const EstimatorOptions& o)
    : m_(m), w_(where) {
  o.validate();
  if (!m || !home) throw Error(Status::InvalidArgument, "StateEstimator: null model or home state");
  nv_ = m->nv;
  nj_ = static_cast<int>(w_.qadr.size());
  if (w_.dadr.size() != w_.qadr.size() || nj_ == 0)
    throw Error(Status::InvalidArgument, "StateEstimator: qadr and dadr need one entry per joint");
  if (A.rows() != 2 * nv_ || A.cols() != 2 * nv_ || B.rows() != 2 * nv_ || B.cols() != nj_ || G.rows() != 2 * nv_ ||
      G.cols() != nj_)
    throw Error(Status::Shape, "StateEstimator: A must be 2nv × 2nv, B and G 2nv × joints (2nv = " +
                                   std::to_string(2 * nv_) + ")");
  for (int b : {w_.imu_body, w_.feet[0], w_.feet[1]})
    if (b < 0 || b >= m->nbody) throw Error(Status::InvalidArgument, "StateEstimator: bad IMU or foot body id");
  if (w_.root_dof < 0 || w_.root_dof + 6 > nv_) throw Error(Status::InvalidArgument, "StateEstimator: bad root dof");
  ny_ = 2 * nj_ + 6 + 24;
  y_.setZero(ny_);
  h_.setZero(ny_);
  dx_.setZero(2 * nv_ + nj_);
  dist_.setZero(nj_);

  // C = ∂h/∂x at home, by central differences in tangent space (footholds: home's feet).
  const int n = 2 * nv_;
  mjData* work = mj_makeData(m);
  if (!work) throw Error(Status::Internal, "StateEstimator: MuJoCo allocation failed");
  mj_copyData(work, m, home);
  reset(work);
  Eigen::MatrixXd C(ny_, n);
  Eigen::VectorXd yp(ny_), ym(ny_), dx(n);
  const double eps = 1e-6;
  auto eval = [&](Eigen::Ref<Eigen::VectorXd> out) {
    mj_copyData(work, m, home);
    mj_integratePos(m, work->qpos, dx.data(), 1.0);
    for (int k = 0; k < nv_; ++k) work->qvel[k] += dx[nv_ + k];
    measure(work, out);
  };
  for (int i = 0; i < n; ++i) {
    dx.setZero();
    dx[i] = eps;
    eval(yp);
    dx[i] = -eps;
    eval(ym);
    C.col(i) = (yp - ym) / (2 * eps);
  }
  mj_deleteData(work);

  Eigen::VectorXd qdiag(n);
  for (int k = 0; k < nv_; ++k) {
    const bool root = k >= w_.root_dof && k < w_.root_dof + 6;
    qdiag[k] = std::pow(root ? o.root_pos_std : o.joint_pos_std, 2);
    qdiag[nv_ + k] = std::pow(root ? o.root_vel_std : o.joint_vel_std, 2);
  }
  // Input noise through B (the torque noise and gain errors act where the targets do): it keeps
  // the filter from trusting the model in exactly the directions the controller moves the robot,
  // which is what gives the LQG loop its robustness back (loop transfer recovery).
  const Eigen::MatrixXd Q = Eigen::MatrixXd(qdiag.asDiagonal()) + o.input_std * o.input_std * B * B.transpose();
  Eigen::VectorXd rd(ny_);
  auto var = [&](double scale, double floor) { return std::pow(scale * o.level, 2) / 3.0 + floor * floor; };
  rd.segment(0, nj_).setConstant(var(o.scales.dof_pos, o.q_floor));
  rd.segment(nj_, nj_).setConstant(var(o.scales.dof_vel, o.qd_floor));
  rd.segment(2 * nj_, 3).setConstant(var(o.scales.ang_vel, o.gyro_floor));
  rd.segment(2 * nj_ + 3, 3).setConstant(var(o.scales.gravity, o.gravity_floor));
  for (int f = 0; f < 2; ++f) {
    const int b = 2 * nj_ + 6 + 12 * f;
    rd.segment(b, 3).setConstant(o.foot_pos_std * o.foot_pos_std);
    rd.segment(b + 3, 3).setConstant(o.foot_rot_std * o.foot_rot_std);
    rd.segment(b + 6, 3).setConstant(o.foot_ang_vel_std * o.foot_ang_vel_std);  // [angular; linear]
    rd.segment(b + 9, 3).setConstant(o.foot_vel_std * o.foot_vel_std);
  }
  const Eigen::MatrixXd R = rd.asDiagonal();

  // The augmented state z = [x; d]: d (a generalized force on each joint) is a random walk that
  // moves x through G. Q, C and A grow by the joints' block.
  const int na = n + nj_;
  Eigen::MatrixXd Aa = Eigen::MatrixXd::Zero(na, na), Ca = Eigen::MatrixXd::Zero(ny_, na), Qa = Eigen::MatrixXd::Zero(na, na);
  Aa.topLeftCorner(n, n) = A;
  Aa.topRightCorner(n, nj_) = G;
  Aa.bottomRightCorner(nj_, nj_).setIdentity();
  Ca.leftCols(n) = C;
  Qa.topLeftCorner(n, n) = Q;
  Qa.bottomRightCorner(nj_, nj_).diagonal().setConstant(o.disturbance_std * o.disturbance_std);

  // Filter Riccati equation (prior covariance P): P ← A (P − P Cᵀ S⁻¹ C P) Aᵀ + Q.
  Eigen::MatrixXd P = Qa, K(na, ny_);
  bool converged = false;
  for (int it = 0; it < 20000; ++it) {
    const Eigen::MatrixXd S = Ca * P * Ca.transpose() + R;
    K = S.ldlt().solve(Ca * P).transpose();  // P Cᵀ S⁻¹ (P, S symmetric)
    Eigen::MatrixXd Pn = Aa * (P - K * Ca * P) * Aa.transpose() + Qa;
    Pn = 0.5 * (Pn + Pn.transpose());
    const double change = (Pn - P).cwiseAbs().maxCoeff();
    P = Pn;
    if (!P.allFinite()) break;
    if (change <= 1e-10 * std::max(1.0, P.cwiseAbs().maxCoeff())) {
      converged = true;
      break;
    }
  }
  if (!converged) throw Error(Status::Internal, "StateEstimator: the filter Riccati iteration did not converge");
  const Eigen::MatrixXd S = Ca * P * Ca.transpose() + R;
  L_ = S.ldlt().solve(Ca * P).transpose();
  const Eigen::MatrixXd F = (Eigen::MatrixXd::Identity(na, na) - L_ * Ca) * Aa;
  radius_ = F.eigenvalues().cwiseAbs().maxCoeff();
}

void StateEstimator::reset(mjData* d) noexcept {
  dist_.setZero();
  mj_kinematics(m_, d);
  for (int f = 0; f < 2; ++f) {
    const int b = w_.feet[f];
    const double* q = d->xquat + 4 * b;
    hold_rot_[f] = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
    hold_pos_[f] = Eigen::Map<const Eigen::Vector3d>(d->xpos + 3 * b) + hold_rot_[f] * w_.sole_offset;
  }
}

void StateEstimator::measure(mjData* d, Eigen::Ref<Eigen::VectorXd> out) const noexcept {
  mj_kinematics(m_, d);
  mj_comPos(m_, d);
  mj_comVel(m_, d);
  for (int i = 0; i < nj_; ++i) {
    out[i] = d->qpos[w_.qadr[static_cast<std::size_t>(i)]];
    out[nj_ + i] = d->qvel[w_.dadr[static_cast<std::size_t>(i)]];
  }
  mjtNum vel[6];
  mj_objectVelocity(m_, d, mjOBJ_BODY, w_.imu_body, vel, 1);  // [angular; linear], local frame
  for (int k = 0; k < 3; ++k) out[2 * nj_ + k] = vel[k];
  // xmat is row-major R (body → world); gravity in the body frame is Rᵀ (0, 0, −1) = −(row 2).
  const double* R = d->xmat + 9 * w_.imu_body;
  for (int k = 0; k < 3; ++k) out[2 * nj_ + 3 + k] = -R[6 + k];
  // The stance feet: sole offset from its foothold, orientation error (rotation vector), velocity.
  for (int f = 0; f < 2; ++f) {
    const int b = w_.feet[f], o = 2 * nj_ + 6 + 12 * f;
    const double* q = d->xquat + 4 * b;
    const Eigen::Quaterniond rot = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
    const Eigen::Vector3d sole = Eigen::Map<const Eigen::Vector3d>(d->xpos + 3 * b) + rot * w_.sole_offset;
    out.segment<3>(o) = sole - hold_pos_[f];
    const Eigen::Quaterniond e = hold_rot_[f].conjugate() * rot;
    out.segment<3>(o + 3) = (e.w() < 0 ? -2.0 : 2.0) * e.vec();
    mj_objectVelocity(m_, d, mjOBJ_BODY, b, vel, 0);  // [angular; linear], world frame
    for (int k = 0; k < 6; ++k) out[o + 6 + k] = vel[k];
  }
}

Status StateEstimator::correct(mjData* d, const SensorReading& y) noexcept {
  if (!d || y.q.size() != nj_ || y.qd.size() != nj_) return Status::Shape;
  if (!y.q.allFinite() || !y.qd.allFinite() || !y.gyro.allFinite() || !y.gravity.allFinite()) return Status::NonFinite;
  y_.segment(0, nj_) = y.q;
  y_.segment(nj_, nj_) = y.qd;
  y_.segment<3>(2 * nj_) = y.gyro;
  y_.segment<3>(2 * nj_ + 3) = y.gravity;  // the stance terms' measurement stays 0
  measure(d, h_);
  h_ = y_ - h_;  // the innovation
  dx_.noalias() = L_ * h_;
  mj_integratePos(m_, d->qpos, dx_.data(), 1.0);
  for (int k = 0; k < nv_; ++k) d->qvel[k] += dx_[nv_ + k];
  dist_ += dx_.tail(nj_);
  return Status::Ok;
}

}  // namespace hdc::sim
