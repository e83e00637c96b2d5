// reference_conditioner.cpp — see reference_conditioner.h.
#include "reference_conditioner.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "hdc/error.h"

namespace hdc::sim {

namespace {

double clampd(double x, double lo, double hi) { return std::min(hi, std::max(lo, x)); }
// 0 → 1 with zero first and second derivatives at both ends (no jump in CoM acceleration).
double smootherstep(double x) {
  x = clampd(x, 0.0, 1.0);
  return x * x * x * (x * (6.0 * x - 15.0) + 10.0);
}
double yaw_of(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d R = q.toRotationMatrix();
  return std::atan2(R(1, 0), R(0, 0));
}
Eigen::Quaterniond rot_z(double a) { return Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ())); }
double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

// First-order low-pass run forwards then backwards: no phase lag (the conditioner sees the
// whole motion), starting from the series' own end values.
void filtfilt(std::vector<double>& x, double alpha) {
  if (x.size() < 2 || alpha >= 1.0) return;
  for (std::size_t k = 1; k < x.size(); ++k) x[k] = x[k - 1] + alpha * (x[k] - x[k - 1]);
  for (std::size_t k = x.size() - 1; k-- > 0;) x[k] = x[k + 1] + alpha * (x[k] - x[k + 1]);
}

}  // namespace

void ConditionerOptions::validate() const {
  auto bad = [](const std::string& field, const std::string& why) {
    throw Error(Status::InvalidArgument, "reference conditioner: " + field + " " + why);
  };
  if (!(blend_seconds >= 0 && blend_seconds <= 10)) bad("blend_seconds", "must be in [0, 10] s");
  if (!(smooth_seconds >= 0 && smooth_seconds <= 1)) bad("smooth_seconds", "must be in [0, 1] s");
  if (!(pelvis_smooth_seconds >= 0 && pelvis_smooth_seconds <= 2)) bad("pelvis_smooth_seconds", "must be in [0, 2] s");
  if (!(velocity_fraction > 0 && velocity_fraction <= 1)) bad("velocity_fraction", "must be in (0, 1]");
  if (!(limit_margin >= 0 && limit_margin <= 0.2)) bad("limit_margin", "must be in [0, 0.2] rad");
  if (!(max_shift_x >= 0 && max_shift_x <= 0.3 && max_shift_y >= 0 && max_shift_y <= 0.3))
    bad("max_shift_x/max_shift_y", "must be in [0, 0.3] m");
  if (!(max_drop >= 0 && max_drop <= 0.5 && max_rise >= 0 && max_rise <= 0.1)) bad("max_drop/max_rise", "out of range");
  if (!(max_roll >= 0 && max_pitch >= 0 && max_yaw >= 0 && max_roll <= 1 && max_pitch <= 1 && max_yaw <= 3.2))
    bad("max_roll/max_pitch/max_yaw", "out of range");
  if (!(com_margin >= 0 && com_margin <= 0.1 && zmp_margin >= -0.05 && zmp_margin <= 0.1))
    bad("com_margin/zmp_margin", "out of range");
  if (!(max_balance_shift >= 0 && max_balance_shift <= 0.2)) bad("max_balance_shift", "must be in [0, 0.2] m");
  if (!(balance_passes >= 1 && balance_passes <= 20)) bad("balance_passes", "must be in [1, 20]");
  if (!(pass_through_tolerance >= 0 && pass_through_tolerance <= 0.1)) bad("pass_through_tolerance", "must be in [0, 0.1] m");
  if (!(contact_height > 0 && contact_speed > 0)) bad("contact_height/contact_speed", "must be positive");
}

ReferenceConditioner::ReferenceConditioner(const RobotSpec& spec, const mjModel* model, ConditionerOptions options)
    : opt_(options), solver_(spec, model, "the simulator's model of '" + spec.source + "'") {
  opt_.validate();
  home_foot_pos_ = solver_.foot_pos;
  home_foot_quat_ = solver_.foot_quat;
}

const ReferenceMotion& ReferenceConditioner::condition(const ReferenceMotion& raw, const mjData* d) {
  const int r = solver_.root_qadr;
  const Eigen::Vector3d pos(d->qpos[r], d->qpos[r + 1], d->qpos[r + 2]);
  const Eigen::Quaterniond quat(d->qpos[r + 3], d->qpos[r + 4], d->qpos[r + 5], d->qpos[r + 6]);
  Eigen::VectorXd q(solver_.nj);
  for (int j = 0; j < solver_.nj; ++j) q[j] = d->qpos[solver_.qadr[static_cast<std::size_t>(j)]];
  return condition(raw, pos, quat.normalized(), q);
}

// The feet targets: the home stance (both feet flat at their home height, home width) placed
// under the robot's feet at the start — their midpoint and mean heading. Not the feet exactly
// where they are: without ankle roll, two flat feet only fit the hips' own width.
void ReferenceConditioner::plant_feet(const Eigen::Vector3d& root_pos, const Eigen::Quaterniond& root_quat,
                                      const Eigen::VectorXd& q) {
  StanceSolver& S = solver_;
  S.set_pose(root_pos, root_quat, q);
  S.forward();
  const std::size_t nf = S.foot_body.size();
  Eigen::Vector3d mid = Eigen::Vector3d::Zero(), home_mid = Eigen::Vector3d::Zero();
  double yaw = 0;
  for (std::size_t f = 0; f < nf; ++f) {
    mid += S.body_pos(S.foot_body[f]) / static_cast<double>(nf);
    home_mid += home_foot_pos_[f] / static_cast<double>(nf);
    yaw += wrap(yaw_of(S.body_quat(S.foot_body[f])) - yaw_of(home_foot_quat_[f])) / static_cast<double>(nf);
  }
  const Eigen::Quaterniond R = rot_z(yaw);
  for (std::size_t f = 0; f < nf; ++f) {
    Eigen::Vector3d p = mid + R * (home_foot_pos_[f] - home_mid);
    p.z() = home_foot_pos_[f].z();
    S.foot_pos[f] = p;
    S.foot_quat[f] = R * home_foot_quat_[f];
  }
}

// The raw reference's feet by FK: slide, lift, contacts, limit overshoot. True when it is
// standable as it is: feet on the planted targets throughout, joints within their limits.
bool ReferenceConditioner::measure_raw(const ReferenceMotion& raw) {
  StanceSolver& S = solver_;
  const int N = raw.num_frames(), nf = static_cast<int>(S.foot_body.size());
  std::vector<std::vector<Eigen::Vector3d>> feet(static_cast<std::size_t>(nf), std::vector<Eigen::Vector3d>(static_cast<std::size_t>(N)));
  bool standable = true;
  double over = 0;
  for (int k = 0; k < N; ++k) {
    const MotionSample& f = raw.frame(k);
    for (int j = 0; j < S.nj; ++j) over = std::max({over, f.q[j] - S.upper[j], S.lower[j] - f.q[j]});
    S.set_pose(f.root_pos, f.root_quat, f.q);
    mj_kinematics(S.m, S.d);
    for (int i = 0; i < nf; ++i) {
      const auto is = static_cast<std::size_t>(i);
      feet[is][static_cast<std::size_t>(k)] = S.body_pos(S.foot_body[is]);
      if ((S.body_pos(S.foot_body[is]) - S.foot_pos[is]).norm() > opt_.pass_through_tolerance ||
          rot_error(S.body_quat(S.foot_body[is]), S.foot_quat[is]).norm() > 0.05)
        standable = false;
    }
  }
  report_.raw_limit_overshoot_rad = std::max(0.0, over);
  report_.raw_foot_slide_m = report_.raw_foot_lift_m = 0;
  std::vector<char> both(static_cast<std::size_t>(N), 1);
  for (int i = 0; i < nf; ++i) {
    const auto& p = feet[static_cast<std::size_t>(i)];
    double zmin = std::numeric_limits<double>::infinity();
    for (const auto& v : p) zmin = std::min(zmin, v.z());
    for (int k = 0; k < N; ++k) {
      const auto ks = static_cast<std::size_t>(k);
      report_.raw_foot_slide_m = std::max(report_.raw_foot_slide_m, (p[ks] - p[0]).head<2>().norm());
      report_.raw_foot_lift_m = std::max(report_.raw_foot_lift_m, p[ks].z() - zmin);
      const std::size_t a = k > 0 ? ks - 1 : ks, b = k + 1 < N ? ks + 1 : ks;
      const double speed = b > a ? (p[b] - p[a]).head<2>().norm() / ((b - a) * raw.dt()) : 0.0;
      if (!(p[ks].z() < zmin + opt_.contact_height && speed < opt_.contact_speed)) both[ks] = 0;
    }
  }
  report_.raw_contact_fraction =
      N > 0 ? static_cast<double>(std::count(both.begin(), both.end(), 1)) / N : 0.0;
  return standable && over <= 1e-9;
}

const ReferenceMotion& ReferenceConditioner::condition(const ReferenceMotion& raw, const Eigen::Vector3d& p_s,
                                                       const Eigen::Quaterniond& quat_s, const Eigen::VectorXd& q_s) {
  StanceSolver& S = solver_;
  const int nj = S.nj, N = raw.num_frames();
  if (raw.frame(0).q.size() != nj || q_s.size() != nj)
    throw Error(Status::Shape, "reference conditioner: the motion or start state has the wrong number of joints");
  report_ = ConditionerReport{};
  plant_feet(p_s, quat_s, q_s);
  if (measure_raw(raw)) {
    report_.pass_through = true;
    return raw;
  }
  const double dt = raw.dt(), fps = 1.0 / dt;
  const double alpha = opt_.smooth_seconds > 0 ? dt / (opt_.smooth_seconds + dt) : 1.0;
  const auto n = static_cast<std::size_t>(N);

  // Upper body and pelvis targets from the raw reference (relative to its first frame).
  const MotionSample& r0 = raw.frame(0);
  const double yaw0 = yaw_of(r0.root_quat), yaw_s = yaw_of(quat_s);
  std::vector<std::vector<double>> ub(static_cast<std::size_t>(nj), std::vector<double>(n));
  std::vector<double> px(n), py(n), pz(n), roll(n), pitch(n), yaw(n);
  double yaw_prev = 0, yaw_unwrapped = 0;
  for (int k = 0; k < N; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    const MotionSample& f = raw.frame(k);
    for (int j = 0; j < nj; ++j)
      ub[static_cast<std::size_t>(j)][ks] = clampd(f.q[j], S.lower[j] + opt_.limit_margin, S.upper[j] - opt_.limit_margin);
    const Eigen::Vector3d dp = rot_z(-yaw0) * (f.root_pos - r0.root_pos);
    px[ks] = dp.x();
    py[ks] = dp.y();
    pz[ks] = f.root_pos.z();
    const double yk = yaw_of(f.root_quat);
    yaw_unwrapped += k == 0 ? 0.0 : wrap(yk - yaw_prev);
    yaw_prev = yk;
    yaw[ks] = yaw_unwrapped;  // relative to the first frame, unwrapped
    const Eigen::Matrix3d T = (rot_z(-yk) * f.root_quat).toRotationMatrix();  // tilt only
    pitch[ks] = std::asin(clampd(-T(2, 0), -1.0, 1.0));
    roll[ks] = std::atan2(T(2, 1), T(2, 2));
  }
  for (int k = 0; k < N; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    px[ks] = clampd(px[ks], -opt_.max_shift_x, opt_.max_shift_x);
    py[ks] = clampd(py[ks], -opt_.max_shift_y, opt_.max_shift_y);
    pz[ks] = clampd(pz[ks], S.home_pos.z() - opt_.max_drop, S.home_pos.z() + opt_.max_rise);
    roll[ks] = clampd(roll[ks], -opt_.max_roll, opt_.max_roll);
    pitch[ks] = clampd(pitch[ks], -opt_.max_pitch, opt_.max_pitch);
    yaw[ks] = clampd(yaw[ks], -opt_.max_yaw, opt_.max_yaw);
  }
  // Clamped first, then filtered: the filter rounds the clamp's corners off (and a convex
  // average of values inside a range stays inside it).
  const double alpha_pelvis = opt_.pelvis_smooth_seconds > 0 ? dt / (opt_.pelvis_smooth_seconds + dt) : 1.0;
  for (auto* s : {&px, &py, &pz}) filtfilt(*s, alpha_pelvis);
  for (auto* s : {&roll, &pitch, &yaw}) filtfilt(*s, alpha);
  for (int j = 0; j < nj; ++j) {
    if (S.is_leg[static_cast<std::size_t>(j)]) continue;
    auto& s = ub[static_cast<std::size_t>(j)];
    filtfilt(s, alpha);
    const double step = opt_.velocity_fraction * S.vel_limit[j] * dt;
    for (std::size_t k = 1; k < n; ++k) s[k] = clampd(s[k], s[k - 1] - step, s[k - 1] + step);
  }

  // Blended targets: from the start state into the conditioned reference.
  std::vector<Eigen::Vector3d> want_pos(n);
  std::vector<Eigen::Quaterniond> want_quat(n);
  std::vector<double> w(n);
  Eigen::MatrixXd qub(nj, N);
  for (int k = 0; k < N; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    w[ks] = opt_.blend_seconds > 0 ? smootherstep(k * dt / opt_.blend_seconds) : 1.0;
    const Eigen::Vector3d shift = rot_z(yaw_s) * Eigen::Vector3d(px[ks], py[ks], 0.0);
    const Eigen::Vector3d target(p_s.x() + shift.x(), p_s.y() + shift.y(), pz[ks]);
    want_pos[ks] = (1 - w[ks]) * p_s + w[ks] * target;
    const Eigen::Quaterniond qt = rot_z(yaw_s + yaw[ks]) * Eigen::Quaterniond(Eigen::AngleAxisd(pitch[ks], Eigen::Vector3d::UnitY())) *
                                  Eigen::Quaterniond(Eigen::AngleAxisd(roll[ks], Eigen::Vector3d::UnitX()));
    want_quat[ks] = quat_s.slerp(w[ks], qt).normalized();
    for (int j = 0; j < nj; ++j) qub(j, k) = (1 - w[ks]) * q_s[j] + w[ks] * ub[static_cast<std::size_t>(j)][ks];
  }

  // Legs by the feet-planted IK, then balance: passes that shift the pelvis target where the
  // CoM or the ZMP comes too close to the edge of the support polygon.
  MotionClip clip;
  clip.fps = fps;
  clip.root_pos.resize(n);
  clip.root_quat.resize(n);
  clip.q.resize(nj, N);
  std::vector<Eigen::Vector3d> com(n);
  std::vector<double> corr_x(n, 0.0), corr_y(n, 0.0), need_x(n), need_y(n);
  SupportPolygon polygon;
  Eigen::VectorXd qk(nj);
  const int wd = static_cast<int>(std::lround(0.4 * fps));
  const double sigma = 0.15 * fps;
  for (int pass = 0; pass < opt_.balance_passes; ++pass) {
    S.set_pose(p_s, quat_s, q_s);
    report_.max_foot_error_m = 0;
    for (int k = 0; k < N; ++k) {
      const auto ks = static_cast<std::size_t>(k);
      for (int j = 0; j < nj; ++j)
        if (!S.is_leg[static_cast<std::size_t>(j)]) S.d->qpos[S.qadr[static_cast<std::size_t>(j)]] = qub(j, k);
      const Eigen::Vector3d wp = want_pos[ks] + w[ks] * Eigen::Vector3d(corr_x[ks], corr_y[ks], 0.0);
      report_.max_foot_error_m = std::max(report_.max_foot_error_m, S.solve_legs(wp, want_quat[ks], nullptr));
      if (pass == 0 && k == 0) polygon = S.soles_polygon();
      S.get_pose(clip.root_pos[ks], clip.root_quat[ks], qk);
      clip.q.col(k) = qk;
      com[ks] = S.com();
    }
    bool need = false;
    report_.min_com_margin_m = report_.min_zmp_margin_m = std::numeric_limits<double>::infinity();
    for (int k = 0; k < N; ++k) {
      const auto ks = static_cast<std::size_t>(k);
      need_x[ks] = need_y[ks] = 0;
      auto ask = [&](double margin, double wanted, const Eigen::Vector2d& nrm) {
        if (margin >= wanted) return;
        const Eigen::Vector2d s = -(wanted - margin + 0.002) / 0.8 * nrm;
        if (std::abs(s.x()) > std::abs(need_x[ks])) need_x[ks] = s.x();
        if (std::abs(s.y()) > std::abs(need_y[ks])) need_y[ks] = s.y();
        need = true;
      };
      Eigen::Vector2d nrm;
      const double cm = polygon.inside_distance(com[ks].head<2>(), &nrm);
      report_.min_com_margin_m = std::min(report_.min_com_margin_m, cm);
      ask(cm, opt_.com_margin, nrm);
      if (k == 0 || k == N - 1) continue;
      const double zm = polygon.inside_distance(cart_table_zmp(com[ks - 1], com[ks], com[ks + 1], fps, S.ground_z), &nrm);
      report_.min_zmp_margin_m = std::min(report_.min_zmp_margin_m, zm);
      ask(zm, opt_.zmp_margin, nrm);
    }
    if (!need || pass + 1 == opt_.balance_passes) break;
    const auto ax = spread(need_x, wd, sigma), ay = spread(need_y, wd, sigma);
    for (std::size_t k = 0; k < n; ++k) {
      corr_x[k] = clampd(corr_x[k] + ax[k], -opt_.max_balance_shift, opt_.max_balance_shift);
      corr_y[k] = clampd(corr_y[k] + ay[k], -opt_.max_balance_shift, opt_.max_balance_shift);
    }
  }
  report_.max_velocity_ratio = 0;
  for (int k = 1; k + 1 < N; ++k)
    for (int j = 0; j < nj; ++j)
      report_.max_velocity_ratio = std::max(report_.max_velocity_ratio,
                                            std::abs(clip.q(j, k + 1) - clip.q(j, k - 1)) * 0.5 * fps / S.vel_limit[j]);
  result_ = std::make_unique<ReferenceMotion>(clip, raw.model_ptr(), dt);
  return *result_;
}

}  // namespace hdc::sim
