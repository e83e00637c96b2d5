// oracle.cpp — see oracle.h and docs/oracle.md.
#include "oracle.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "hdc/error.h"

namespace hdc::sim {

void OracleConfig::validate() const {
  const auto n = static_cast<Eigen::Index>(joint_names.size());
  if (n == 0) throw Error(Status::InvalidArgument, "OracleConfig: joint_names is empty");
  if (root_body.empty()) throw Error(Status::InvalidArgument, "OracleConfig: root_body is empty");
  if (left_foot.empty() || right_foot.empty())
    throw Error(Status::InvalidArgument, "OracleConfig: left_foot/right_foot are empty (the robot spec's \"feet\")");
  if (!sole_offset.allFinite()) throw Error(Status::InvalidArgument, "OracleConfig: sole_offset is not finite");
  if (kp.size() != n || kd.size() != n || home_q.size() != n)
    throw Error(Status::Shape, "OracleConfig: kp, kd and home_q need one entry per joint (" + std::to_string(n) +
                                   "), got " + std::to_string(kp.size()) + ", " + std::to_string(kd.size()) +
                                   ", " + std::to_string(home_q.size()));
  if ((kp.array() <= 0).any() || (kd.array() < 0).any() || !kp.allFinite() || !kd.allFinite())
    throw Error(Status::InvalidArgument, "OracleConfig: kp must be > 0 and kd >= 0");
  if (decimation < 1) throw Error(Status::InvalidArgument, "OracleConfig: decimation must be >= 1");
  if (latency_steps < 0 || max_latency_steps < latency_steps)
    throw Error(Status::InvalidArgument, "OracleConfig: need 0 <= latency_steps <= max_latency_steps");
  if (!(dob_time_constant >= 0)) throw Error(Status::InvalidArgument, "OracleConfig: dob_time_constant must be >= 0");
  if (!(home_height > 0)) throw Error(Status::InvalidArgument, "OracleConfig: home_height must be > 0");
  for (double w : {w_joint, w_joint_vel, w_root_tilt, w_root_height, w_root_vel})
    if (!(w >= 0)) throw Error(Status::InvalidArgument, "OracleConfig: LQR weights must be >= 0");
  if (!(r_action > 0)) throw Error(Status::InvalidArgument, "OracleConfig: r_action must be > 0");
  if (sensing) {
    if (imu_body.empty()) throw Error(Status::InvalidArgument, "OracleConfig: a sensing oracle needs imu_body (the robot spec's)");
    estimator.validate();
  }
}

namespace {
constexpr double kDiscount = 0.998;  // per control period

int find_id(const mjModel* m, int type, const std::string& name, const char* what) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) throw Error(Status::InvalidArgument, std::string("Oracle: the model has no ") + what + " '" + name + "'");
  return id;
}
}  // namespace

Oracle::Oracle(const mjModel* m, const OracleConfig& config) : cfg_(config) {
  cfg_.validate();
  if (!m) throw Error(Status::InvalidArgument, "Oracle: null mjModel");
  nj_ = static_cast<int>(cfg_.joint_names.size());
  nv_ = m->nv;
  nq_ = m->nq;
  root_body_ = find_id(m, mjOBJ_BODY, cfg_.root_body, "body");
  const int root_jnt = m->body_jntadr[root_body_];
  if (root_jnt < 0 || m->jnt_type[root_jnt] != mjJNT_FREE)
    throw Error(Status::InvalidArgument, "Oracle: root body '" + cfg_.root_body + "' has no free joint");
  root_qpos_ = m->jnt_qposadr[root_jnt];
  root_dof_ = m->jnt_dofadr[root_jnt];
  foot_[0] = find_id(m, mjOBJ_BODY, cfg_.left_foot, "body");
  foot_[1] = find_id(m, mjOBJ_BODY, cfg_.right_foot, "body");
  effort_.resize(nj_);
  for (int i = 0; i < nj_; ++i) {
    const int j = find_id(m, mjOBJ_JOINT, cfg_.joint_names[i], "joint");
    if (m->jnt_type[j] != mjJNT_HINGE && m->jnt_type[j] != mjJNT_SLIDE)
      throw Error(Status::InvalidArgument, "Oracle: joint '" + cfg_.joint_names[i] + "' is not a hinge");
    qadr_.push_back(m->jnt_qposadr[j]);
    dadr_.push_back(m->jnt_dofadr[j]);
    // The effort limit = ctrlrange of the motor driving this joint.
    effort_[i] = 0;
    for (int u = 0; u < m->nu; ++u)
      if (m->actuator_trntype[u] == mjTRN_JOINT && m->actuator_trnid[2 * u] == j)
        effort_[i] = std::max(std::abs(m->actuator_ctrlrange[2 * u]), std::abs(m->actuator_ctrlrange[2 * u + 1]));
    if (effort_[i] <= 0)
      throw Error(Status::InvalidArgument, "Oracle: joint '" + cfg_.joint_names[i] + "' has no limited motor");
  }
  model_ = mj_copyModel(nullptr, m);
  ref_ = mj_makeData(model_);
  pred_ = mj_makeData(model_);
  prev_ = mj_makeData(model_);
  est_ = mj_makeData(model_);
  if (!model_ || !ref_ || !pred_ || !prev_ || !est_) throw Error(Status::Internal, "Oracle: MuJoCo allocation failed");

  qpos_ref_.setZero(nq_);
  qvel_ref_.setZero(nv_);
  qvel_prev_.setZero(nv_);
  qacc_ref_.setZero(nv_);
  tau_id_.setZero(nv_);
  tau_ff_.setZero(nj_);
  dx_.setZero(2 * nv_);
  a_.setZero(nj_);
  dist_.setZero(nv_);
  resid_.setZero(nv_);
  dres_.setZero(nv_);
  jac_.setZero(12, nv_);
  jact_root_.setZero(6, 12);
  wrench_w_.setIdentity();
  // Contact-wrench split: moments cost like forces at a 0.1 m lever, so the vertical load is
  // shared by the feet and the sole moments (centre of pressure offsets) stay small.
  for (int f = 0; f < 2; ++f)
    for (int k = 3; k < 6; ++k) wrench_w_(6 * f + k, 6 * f + k) = 100.0;
  cmd_.setZero(nj_, cfg_.max_latency_steps + cfg_.decimation);
  latency_ = cfg_.latency_steps;
  linearize_and_solve();
}

Oracle::~Oracle() {
  mj_deleteData(est_);
  mj_deleteData(prev_);
  mj_deleteData(pred_);
  mj_deleteData(ref_);
  mj_deleteModel(model_);
}

void Oracle::reset(const mjData* d, int latency_steps) {
  if (latency_steps > cfg_.max_latency_steps)
    throw Error(Status::InvalidArgument, "Oracle::reset: latency of " + std::to_string(latency_steps) +
                                             " steps exceeds max_latency_steps " + std::to_string(cfg_.max_latency_steps));
  if (latency_steps >= 0) latency_ = latency_steps;
  have_prev_ = false;
  dist_.setZero();
  for (int i = 0; i < nj_; ++i) cmd_(i, 0) = d->qpos[qadr_[i]];
  for (int c = 1; c < cmd_.cols(); ++c) cmd_.col(c) = cmd_.col(0);
  pushes_ = cmd_.cols();
  if (estimator_) {
    mj_copyData(est_, model_, d);
    estimator_->reset(est_);
  }
}

void Oracle::set_reference_state(const MotionSample& ref) {
  double* qp = qpos_ref_.data();
  for (int k = 0; k < nq_; ++k) qp[k] = model_->qpos0[k];
  qp[root_qpos_ + 0] = ref.root_pos.x();
  qp[root_qpos_ + 1] = ref.root_pos.y();
  qp[root_qpos_ + 2] = ref.root_pos.z();
  const Eigen::Quaterniond rq = ref.root_quat.normalized();
  qp[root_qpos_ + 3] = rq.w();
  qp[root_qpos_ + 4] = rq.x();
  qp[root_qpos_ + 5] = rq.y();
  qp[root_qpos_ + 6] = rq.z();
  qvel_ref_.setZero();
  // Free-joint velocity: linear in the world frame, angular in the body frame.
  qvel_ref_.segment<3>(root_dof_) = ref.root_lin_vel;
  qvel_ref_.segment<3>(root_dof_ + 3) = rq.conjugate() * ref.root_ang_vel;
  const bool has_qd = ref.qd.size() == nj_;
  for (int i = 0; i < nj_; ++i) {
    qp[qadr_[i]] = ref.q[i];
    qvel_ref_[dadr_[i]] = has_qd ? ref.qd[i] : 0.0;
  }
}

// Joint torques that realise the reference acceleration with the feet as the only support:
// τ = M q̈ + c − Jcᵀ f, with the contact wrenches f (6 per sole) chosen as the weighted
// least-norm solution of the root rows (the root has no actuator: (M q̈ + c)_root = (Jcᵀ f)_root).
void Oracle::feedforward_torque() {
  mjData* d = ref_;
  for (int k = 0; k < nq_; ++k) d->qpos[k] = qpos_ref_[k];
  for (int k = 0; k < nv_; ++k) {
    d->qvel[k] = qvel_ref_[k];
    d->qacc[k] = cfg_.inertia_ff ? qacc_ref_[k] : 0.0;
  }
  mj_kinematics(model_, d);
  mj_comPos(model_, d);
  mj_comVel(model_, d);
  mj_rne(model_, d, 1, tau_id_.data());
  for (int k = 0; k < nv_; ++k)  // armature and joint damping are not part of the RNE
    tau_id_[k] += model_->dof_armature[k] * d->qacc[k] + model_->dof_damping[k] * d->qvel[k] - dist_[k];

  for (int f = 0; f < 2; ++f) {
    const int b = foot_[f];
    Eigen::Map<const Eigen::Matrix3d, 0> R(d->xmat + 9 * b);  // row-major → this is Rᵀ
    const Eigen::Vector3d p = Eigen::Map<const Eigen::Vector3d>(d->xpos + 3 * b) + R.transpose() * cfg_.sole_offset;
    // mj_jac writes 3 × nv row-major blocks (nv <= 64 is checked at construction).
    double jacp[3 * 64], jacr[3 * 64];
    mj_jac(model_, d, jacp, jacr, p.data(), b);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < nv_; ++c) {
        jac_(6 * f + r, c) = jacp[r * nv_ + c];
        jac_(6 * f + 3 + r, c) = jacr[r * nv_ + c];
      }
  }
  // G = (Jcᵀ)_root = (Jc[:, root])ᵀ  (6 × 12); f = W⁻¹Gᵀ (G W⁻¹ Gᵀ)⁻¹ b.
  jact_root_.noalias() = jac_.middleCols(root_dof_, 6).transpose();
  Eigen::Matrix<double, 6, 12> GW;
  for (int c = 0; c < 12; ++c) GW.col(c) = jact_root_.col(c) / wrench_w_(c, c);
  const Eigen::Matrix<double, 6, 6> S = GW * jact_root_.transpose();
  const Eigen::Matrix<double, 6, 1> lam = S.ldlt().solve(tau_id_.segment<6>(root_dof_));
  const Eigen::Matrix<double, 12, 1> wrench = GW.transpose() * lam;
  for (int i = 0; i < nj_; ++i) {
    const double t = tau_id_[dadr_[i]] - jac_.col(dadr_[i]).dot(wrench);
    tau_ff_[i] = std::clamp(t, -effort_[i], effort_[i]);
  }
}

// `steps` sim steps of the nominal PD on constant targets a (clipped like the adapter).
void Oracle::pd_steps(mjData* d, const double* a, int steps) const {
  for (int s = 0; s < steps; ++s) {
    for (int k = 0; k < nv_; ++k) d->qfrc_applied[k] = dist_[k];
    for (int i = 0; i < nj_; ++i) {
      const double q = d->qpos[qadr_[i]], qd = d->qvel[dadr_[i]];
      const double t = cfg_.kp[i] * (a[i] - q) - cfg_.kd[i] * qd;
      d->qfrc_applied[dadr_[i]] += std::clamp(t, -effort_[i], effort_[i]);
    }
    mj_step(model_, d);
  }
}

void Oracle::linearize_and_solve() {
  if (nv_ > 64) throw Error(Status::InvalidArgument, "Oracle: models with more than 64 dofs are not supported");
  // Drive the joints through qfrc_applied in the private model (ctrl unused), exactly like the
  // adapter's clipped PD; solver run to a fixed iteration count so finite differences are smooth.
  for (int u = 0; u < model_->nu; ++u) model_->actuator_gear[6 * u] = 0;
  const int iters = model_->opt.iterations;
  const double tol = model_->opt.tolerance;
  model_->opt.tolerance = 0;

  // Linearization point: home posture, feet on the floor, with its own feed-forward targets.
  MotionSample home;
  home.root_pos = Eigen::Vector3d(0, 0, cfg_.home_height);
  home.q = cfg_.home_q;
  set_reference_state(home);
  qacc_ref_.setZero();
  feedforward_torque();
  Eigen::VectorXd a0(nj_);
  for (int i = 0; i < nj_; ++i) a0[i] = cfg_.home_q[i] + tau_ff_[i] / cfg_.kp[i];

  mjData* base = mj_makeData(model_);
  mjData* work = mj_makeData(model_);
  mj_resetData(model_, base);
  for (int k = 0; k < nq_; ++k) base->qpos[k] = qpos_ref_[k];
  mj_forward(model_, base);

  const int n = 2 * nv_, nu = nj_;
  const double eps = 1e-6;
  auto rollout = [&](const Eigen::VectorXd& dx, const Eigen::VectorXd& a, Eigen::VectorXd& qpos_out,
                     Eigen::VectorXd& qvel_out) {
    mj_copyData(work, model_, base);
    mj_integratePos(model_, work->qpos, dx.data(), 1.0);
    for (int k = 0; k < nv_; ++k) work->qvel[k] += dx[nv_ + k];
    pd_steps(work, a.data(), cfg_.decimation);
    qpos_out = Eigen::Map<Eigen::VectorXd>(work->qpos, nq_);
    qvel_out = Eigen::Map<Eigen::VectorXd>(work->qvel, nv_);
  };
  Eigen::VectorXd qp0, qv0, qpp, qvp, qpm, qvm, dplus(n), dminus(n), zero = Eigen::VectorXd::Zero(n);
  rollout(zero, a0, qp0, qv0);
  auto delta = [&](const Eigen::VectorXd& qp, const Eigen::VectorXd& qv, Eigen::VectorXd& out) {
    mj_differentiatePos(model_, out.data(), 1.0, qp0.data(), qp.data());
    out.tail(nv_) = qv - qv0;
  };
  Eigen::MatrixXd A(n, n), B(n, nu);
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXd dx = zero;
    dx[i] = eps;
    rollout(dx, a0, qpp, qvp);
    dx[i] = -eps;
    rollout(dx, a0, qpm, qvm);
    delta(qpp, qvp, dplus);
    delta(qpm, qvm, dminus);
    A.col(i) = (dplus - dminus) / (2 * eps);
  }
  for (int i = 0; i < nu; ++i) {
    Eigen::VectorXd a = a0;
    a[i] += eps;
    rollout(zero, a, qpp, qvp);
    a[i] = a0[i] - eps;
    rollout(zero, a, qpm, qvm);
    delta(qpp, qvp, dplus);
    delta(qpm, qvm, dminus);
    B.col(i) = (dplus - dminus) / (2 * eps);
  }
  mj_deleteData(work);
  model_->opt.iterations = iters;
  model_->opt.tolerance = tol;
  if (cfg_.sensing) {
    // The estimator predicts with the same period map the controller is designed on.
    try {
      EstimatorModel where;
      where.qadr = qadr_;
      where.dadr = dadr_;
      where.root_dof = root_dof_;
      where.imu_body = find_id(model_, mjOBJ_BODY, cfg_.imu_body, "body");
      where.feet[0] = foot_[0];
      where.feet[1] = foot_[1];
      where.sole_offset = cfg_.sole_offset;
      // A generalized force on joint i acts like a target offset of 1 / kp_i.
      Eigen::MatrixXd G(n, nu);
      for (int i = 0; i < nu; ++i) G.col(i) = B.col(i) / cfg_.kp[i];
      estimator_ = std::make_unique<StateEstimator>(model_, base, A, B, G, where, cfg_.estimator);
    } catch (...) {
      mj_deleteData(base);
      throw;
    }
  }
  mj_deleteData(base);

  // Cost: joints and their velocities, pelvis height/tilt and their rates. The pelvis x, y
  // and yaw are not penalised: with the feet planted they are fixed by the joint angles, and
  // a whole-body slide/turn is an uncontrollable (and harmless) integrator.
  Eigen::VectorXd qdiag = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < nj_; ++i) {
    qdiag[dadr_[i]] = cfg_.w_joint;
    qdiag[nv_ + dadr_[i]] = cfg_.w_joint_vel;
  }
  qdiag[root_dof_ + 2] = cfg_.w_root_height;
  qdiag[root_dof_ + 3] = qdiag[root_dof_ + 4] = cfg_.w_root_tilt;
  for (int k = 0; k < 5; ++k) qdiag[nv_ + root_dof_ + k] = cfg_.w_root_vel;
  const Eigen::MatrixXd Q = qdiag.asDiagonal();
  const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(nu, nu) * cfg_.r_action;

  // Riccati iteration (value iteration on the discrete LQR). A small discount keeps the
  // uncontrollable whole-body slide/turn integrators (|λ| = 1 up to finite-difference noise)
  // from accumulating cost; it only matters for modes no input can move.
  const double sg = std::sqrt(kDiscount);
  const Eigen::MatrixXd Ad = sg * A, Bd = sg * B;
  Eigen::MatrixXd P = Q, K(nu, n);
  bool converged = false;
  for (int it = 0; it < 20000; ++it) {
    const Eigen::MatrixXd BtP = Bd.transpose() * P;
    K = (R + BtP * Bd).ldlt().solve(BtP * Ad);
    const Eigen::MatrixXd Pn = Q + Ad.transpose() * P * (Ad - Bd * K);
    const double change = (Pn - P).cwiseAbs().maxCoeff();
    P = 0.5 * (Pn + Pn.transpose());
    if (!P.allFinite()) break;
    if (change <= 1e-8 * std::max(1.0, P.cwiseAbs().maxCoeff())) {
      converged = true;
      break;
    }
  }
  if (!converged) throw Error(Status::Internal, "Oracle: the LQR Riccati iteration did not converge");
  K_ = K;
  rho_ = (A - B * K_).eigenvalues().cwiseAbs().maxCoeff();
}

// Replays the last control period on the nominal model from the stored previous state, with the
// targets the latency queue applied and the current disturbance estimate, into `out`.
void Oracle::replay_last_period(mjData* out) const {
  mj_copyData(out, model_, prev_);
  const long first = pushes_ - cfg_.decimation - latency_;
  for (int s = 0; s < cfg_.decimation; ++s) pd_steps(out, commanded(first + s), 1);
}

// Attributes the velocity mismatch resid_ = v_measured − v_predicted of the last period to a
// generalized force, d = M resid / T, low-passed (M of `predicted`).
void Oracle::update_disturbance(const mjData* predicted) {
  mj_mulM(model_, predicted, dres_.data(), resid_.data());
  const double T = model_->opt.timestep * cfg_.decimation;
  const double alpha = T / (cfg_.dob_time_constant + T);
  dist_ += (alpha / T) * dres_;
}

// The reference state of this tick and its acceleration from the previous tick's.
Status Oracle::begin_tick(const MotionSample& ref) {
  if (ref.q.size() != nj_ || (ref.qd.size() != 0 && ref.qd.size() != nj_)) return Status::Shape;
  if (!ref.q.allFinite() || !ref.root_pos.allFinite() || !ref.root_quat.coeffs().allFinite()) return Status::NonFinite;
  set_reference_state(ref);
  if (have_prev_ && cfg_.inertia_ff) {
    const double dt = model_->opt.timestep * cfg_.decimation;
    qacc_ref_ = (qvel_ref_ - qvel_prev_) / dt;
  } else {
    qacc_ref_.setZero();
  }
  qvel_prev_ = qvel_ref_;
  return Status::Ok;
}

Status Oracle::act(const mjModel* m, const mjData* d, const MotionSample& ref, double* targets) {
  if (!m || !d || !targets || m->nq != nq_ || m->nv != nv_ || m->ngeom != model_->ngeom) return Status::InvalidArgument;
  if (estimator_) return Status::State;  // a sensing oracle acts on a SensorReading
  const Status st = begin_tick(ref);
  if (st != Status::Ok) return st;
  if (cfg_.dob_time_constant > 0 && have_prev_) {
    replay_last_period(pred_);
    for (int k = 0; k < nv_; ++k) resid_[k] = d->qvel[k] - pred_->qvel[k];
    update_disturbance(pred_);
  }
  mj_copyData(prev_, model_, d);
  control(d, ref, targets);
  return Status::Ok;
}

Status Oracle::act(const SensorReading& y, const MotionSample& ref, double* targets) {
  if (!estimator_) return Status::State;
  if (!targets) return Status::InvalidArgument;
  const Status st = begin_tick(ref);
  if (st != Status::Ok) return st;
  // Prior: the last period replayed from the previous estimate (at the first tick: the reset state).
  if (have_prev_) replay_last_period(est_);
  const Status cs = estimator_->correct(est_, y);
  if (cs != Status::Ok) return cs;
  // The filter estimates the disturbance itself (in place of the observer of the privileged oracle).
  const Eigen::VectorXd& dj = estimator_->disturbance();
  for (int i = 0; i < nj_; ++i) dist_[dadr_[i]] = dj[i];
  mj_copyData(prev_, model_, est_);
  control(est_, ref, targets);
  return Status::Ok;
}

// The control law on the state x (the simulator's, or the estimate): feed-forward, the latency
// prediction, a = q_ref + τ_ff / kp − K δx.
void Oracle::control(const mjData* x_now, const MotionSample& ref, double* targets) {
  feedforward_torque();
  // With latency, act on the state predicted for the moment this action starts to apply.
  const mjData* x = x_now;
  if (latency_ > 0) {
    mj_copyData(pred_, model_, x_now);
    for (int s = 0; s < latency_; ++s) pd_steps(pred_, commanded(pushes_ - latency_ + s), 1);
    x = pred_;
  }
  // δx = state − reference, root translation in the robot's heading frame.
  mj_differentiatePos(model_, dx_.data(), 1.0, qpos_ref_.data(), x->qpos);
  for (int k = 0; k < nv_; ++k) dx_[nv_ + k] = x->qvel[k] - qvel_ref_[k];
  const double* rq = x->qpos + root_qpos_ + 3;  // w x y z
  const double yaw = std::atan2(2 * (rq[0] * rq[3] + rq[1] * rq[2]), 1 - 2 * (rq[2] * rq[2] + rq[3] * rq[3]));
  const double c = std::cos(yaw), s = std::sin(yaw);
  for (int off : {root_dof_, nv_ + root_dof_}) {
    const double ex = dx_[off], ey = dx_[off + 1];
    dx_[off] = c * ex + s * ey;
    dx_[off + 1] = -s * ex + c * ey;
  }
  a_.noalias() = -K_ * dx_;
  for (int i = 0; i < nj_; ++i) {
    a_[i] += ref.q[i] + tau_ff_[i] / cfg_.kp[i];
    targets[i] = a_[i];
  }
  for (int s = 0; s < cfg_.decimation; ++s) cmd_.col(pushes_++ % cmd_.cols()) = a_;
  have_prev_ = true;
}

}  // namespace hdc::sim
