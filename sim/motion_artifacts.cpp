#include "motion_artifacts.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "hdc/error.h"
#include "hdc/rng.h"

namespace hdc::sim {

namespace {

constexpr double kTwoPi = 6.283185307179586;

uint64_t mix(uint64_t a, uint64_t b) {
  uint64_t x = a ^ (b + 0x9e3779b97f4a7c15ULL + (a << 6) + (a >> 2));
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ULL;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// One independent stream per artifact, so that turning one off does not change the others.
enum Stream : uint64_t { kTrim = 1, kFps, kRoot, kLegs, kJitter, kOvershoot };
Rng stream(uint64_t seed, Stream s) { return Rng(mix(seed, s)); }

void check_probability(double p, const char* field) {
  if (!(p >= 0 && p <= 1))
    throw Error(Status::InvalidArgument, std::string("motion artifacts: ") + field + " must be in [0, 1]");
}
void check_range(double lo, double hi, const char* field) {
  if (!(lo >= 0 && lo <= hi && std::isfinite(hi)))
    throw Error(Status::InvalidArgument, std::string("motion artifacts: ") + field + " needs 0 <= min <= max");
}

// Raised cosine of width w centred at c: 1 at c, 0 beyond c ± w/2.
double bump(double t, double c, double w) {
  const double x = (t - c) / (0.5 * w);
  return std::abs(x) >= 1 ? 0.0 : 0.5 * (1 + std::cos(M_PI * x));
}

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

// The clip at time t (clamped): linear between frames, slerp for the quaternion.
void sample_clip(const MotionClip& c, double t, Eigen::Vector3d& p, Eigen::Quaterniond& r, Eigen::Ref<Eigen::VectorXd> q) {
  const int n = c.num_frames();
  double x = std::clamp(t * c.fps, 0.0, static_cast<double>(n - 1));
  if (std::abs(x - std::round(x)) < 1e-9) x = std::round(x);  // on a frame: that frame exactly
  const int i = std::min(static_cast<int>(std::floor(x)), n - 2);
  const double a = x - i;
  p = (1 - a) * c.root_pos[static_cast<std::size_t>(i)] + a * c.root_pos[static_cast<std::size_t>(i + 1)];
  r = c.root_quat[static_cast<std::size_t>(i)].slerp(a, c.root_quat[static_cast<std::size_t>(i + 1)]).normalized();
  q = (1 - a) * c.q.col(i) + a * c.q.col(i + 1);
}

// Frames t0 + k / fps of `c` up to its end.
MotionClip resample_from(const MotionClip& c, double t0, double fps) {
  MotionClip out;
  out.fps = fps;
  const int n = static_cast<int>(std::floor((c.duration() - t0) * fps + 1e-9)) + 1;
  out.root_pos.resize(static_cast<std::size_t>(n));
  out.root_quat.resize(static_cast<std::size_t>(n));
  out.q.resize(c.q.rows(), n);
  for (int k = 0; k < n; ++k)
    sample_clip(c, t0 + k / fps, out.root_pos[static_cast<std::size_t>(k)], out.root_quat[static_cast<std::size_t>(k)],
                out.q.col(k));
  return out;
}

// The spec's leg joints, per leg: hip yaw, hip roll, hip pitch, knee, ankle (-1 when absent).
struct Leg {
  std::array<int, 5> j{};
  double side = 1;  // +1 left, −1 right (mirrors roll and yaw)
};
std::array<Leg, 2> legs_of(const RobotSpec& spec) {
  static const std::array<const char*, 5> parts = {"hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle"};
  std::array<Leg, 2> legs;
  for (int l = 0; l < 2; ++l) {
    legs[static_cast<std::size_t>(l)].side = l == 0 ? 1 : -1;
    for (std::size_t p = 0; p < parts.size(); ++p)
      legs[static_cast<std::size_t>(l)].j[p] =
          spec.joint_index(std::string(l == 0 ? "left_" : "right_") + parts[p] + "_joint");
  }
  return legs;
}

// The unscaled leg signal: joints x frames (zero outside the legs).
Eigen::MatrixXd leg_signal(const MotionClip& c, const std::array<Leg, 2>& legs, Rng& rng, const MotionArtifactOptions& o) {
  // Swing amplitude per part [rad] at scale 1 (the fit scales them down to the target slide).
  static const std::array<double, 5> swing = {0.25, 0.2, 0.6, 0.7, 0.35};
  const int n = c.num_frames();
  const double T = std::max(c.duration(), 1e-6);
  Eigen::MatrixXd s = Eigen::MatrixXd::Zero(c.q.rows(), n);
  for (const Leg& leg : legs) {
    struct Sine { double a, f, ph; };
    std::array<std::array<Sine, 2>, 5> sines{};
    for (std::size_t p = 0; p < 5; ++p)
      for (std::size_t h = 0; h < 2; ++h)
        sines[p][h] = {swing[p] * rng.uniform(0.3, 1.0) * (h ? 0.5 : 1.0), rng.uniform(o.leg_freq_min_hz, o.leg_freq_max_hz),
                       rng.uniform(0, kTwoPi)};
    const int steps = 1 + static_cast<int>(rng.uniform() * 4);  // 1–4 stepping bumps
    std::array<std::array<double, 3>, 4> step{};                  // centre, width, height
    for (int k = 0; k < steps; ++k) step[static_cast<std::size_t>(k)] = {rng.uniform(0, T), rng.uniform(0.4, 1.0), rng.uniform(0.5, 1.0)};
    const std::array<double, 3> drift = {rng.uniform(-0.3, 0.3), rng.uniform(-0.15, 0.15), rng.uniform(-0.4, 0.4)};
    for (int k = 0; k < n; ++k) {
      const double t = k / c.fps;
      std::array<double, 5> v{};
      for (std::size_t p = 0; p < 5; ++p)
        for (const Sine& sn : sines[p]) v[p] += sn.a * std::sin(kTwoPi * sn.f * t + sn.ph);
      for (int m = 0; m < steps; ++m) {  // a step: thigh forward, knee and ankle flexed
        const auto& st = step[static_cast<std::size_t>(m)];
        const double b = st[2] * bump(t, st[0], st[1]);
        v[2] -= 0.6 * b, v[3] += 1.0 * b, v[4] -= 0.3 * b;
      }
      const double r = smoothstep(t / T);
      v[0] += drift[0] * r, v[1] += drift[1] * r, v[2] += drift[2] * r;
      v[0] *= leg.side, v[1] *= leg.side;
      for (std::size_t p = 0; p < 5; ++p)
        if (leg.j[p] >= 0) s(leg.j[p], k) = v[p];
    }
  }
  return s;
}

void clamp_to_limits(Eigen::MatrixXd& q, const RobotSpec& spec, const std::vector<int>& rows) {
  for (int j : rows) {
    const auto& js = spec.joints[static_cast<std::size_t>(j)];
    q.row(j) = q.row(j).cwiseMax(js.lower).cwiseMin(js.upper);
  }
}

std::vector<int> leg_rows(const std::array<Leg, 2>& legs) {
  std::vector<int> rows;
  for (const Leg& l : legs)
    for (int j : l.j)
      if (j >= 0) rows.push_back(j);
  return rows;
}

}  // namespace

void MotionArtifactOptions::validate() const {
  check_probability(trim_probability, "trim_probability");
  check_probability(frozen_root_probability, "frozen_root_probability");
  check_probability(frozen_root_home_fraction, "frozen_root_home_fraction");
  check_probability(leg_motion_probability, "leg_motion_probability");
  check_probability(jitter_probability, "jitter_probability");
  check_probability(overshoot_probability, "overshoot_probability");
  check_range(trim_min_s, trim_max_s, "trim_min_s/trim_max_s");
  check_range(leg_freq_min_hz, leg_freq_max_hz, "leg_freq_min_hz/leg_freq_max_hz");
  check_range(foot_slide_min_m, foot_slide_max_m, "foot_slide_min_m/foot_slide_max_m");
  check_range(jitter_min_rad, jitter_max_rad, "jitter_min_rad/jitter_max_rad");
  check_range(overshoot_min_rad, overshoot_max_rad, "overshoot_min_rad/overshoot_max_rad");
  if (!(min_seconds >= 0 && std::isfinite(min_seconds)))
    throw Error(Status::InvalidArgument, "motion artifacts: min_seconds must be a finite number >= 0");
  if (!(foot_lift_max_m > 0 && std::isfinite(foot_lift_max_m)))
    throw Error(Status::InvalidArgument, "motion artifacts: foot_lift_max_m must be > 0");
  if (overshoot_max_rad > 0.5)
    throw Error(Status::InvalidArgument, "motion artifacts: overshoot_max_rad must be <= 0.5");
  if (fps_choices.empty()) throw Error(Status::InvalidArgument, "motion artifacts: fps_choices is empty");
  for (double f : fps_choices)
    if (!(f >= 1 && f <= 10000)) throw Error(Status::InvalidArgument, "motion artifacts: fps_choices must be in [1, 10000]");
}

MotionClip resample_clip(const MotionClip& clip, double fps) {
  if (clip.num_frames() < 2 || !(fps >= 1 && fps <= 10000))
    throw Error(Status::InvalidArgument, "resample_clip: needs two frames and an fps in [1, 10000]");
  return resample_from(clip, 0.0, fps);
}

FootExcursion measure_foot_excursion(const MotionClip& clip, const std::shared_ptr<const RobotModel>& robot) {
  const RobotSpec& spec = robot->spec();
  if (!spec.has_feet) throw Error(Status::InvalidArgument, spec.source + ": no \"feet\" section (needed for foot slide)");
  const std::array<int, 2> feet = {robot->frame_index(spec.feet.left), robot->frame_index(spec.feet.right)};
  Kinematics kin(robot);
  FootExcursion e;
  std::array<Eigen::Vector3d, 2> first{};
  std::array<double, 2> lo{}, hi{};
  for (int k = 0; k < clip.num_frames(); ++k) {
    kin.forward(clip.root_pos[static_cast<std::size_t>(k)], clip.root_quat[static_cast<std::size_t>(k)], clip.q.col(k));
    for (std::size_t f = 0; f < 2; ++f) {
      const Eigen::Vector3d p = kin.position(feet[f]) + kin.rotation(feet[f]) * spec.feet.sole_offset;
      if (k == 0) first[f] = p, lo[f] = hi[f] = p.z();
      e.slide_m = std::max(e.slide_m, (p - first[f]).head<2>().norm());
      lo[f] = std::min(lo[f], p.z()), hi[f] = std::max(hi[f], p.z());
      e.lift_m = std::max(e.lift_m, hi[f] - lo[f]);
    }
  }
  return e;
}

ArtifactMotion apply_motion_artifacts(const MotionClip& clean, const std::shared_ptr<const RobotModel>& robot, uint64_t seed,
                                      const MotionArtifactOptions& o) {
  o.validate();
  const RobotSpec& spec = robot->spec();
  if (clean.num_frames() < 2 || clean.q.rows() != spec.num_joints() || clean.q.cols() != clean.num_frames() ||
      static_cast<int>(clean.root_quat.size()) != clean.num_frames())
    throw Error(Status::InvalidArgument, "motion artifacts: the clip needs two frames and " +
                                             std::to_string(spec.num_joints()) + " joints per frame");
  if (!spec.has_feet) throw Error(Status::InvalidArgument, spec.source + ": no \"feet\" section (needed for foot slide)");
  ArtifactMotion out;
  MotionArtifactReport& rep = out.report;
  rep.source_fps = clean.fps;

  // Abrupt start (rounded to a source frame) and the frame rate, in one resampling.
  Rng trim_rng = stream(seed, kTrim);
  const bool trim = trim_rng.uniform() < o.trim_probability;
  const double room = clean.duration() - o.min_seconds;
  if (trim && room >= o.trim_min_s) {
    const double t = trim_rng.uniform(o.trim_min_s, std::min(o.trim_max_s, room));
    rep.trimmed_s = std::floor(t * clean.fps) / clean.fps;
  }
  Rng fps_rng = stream(seed, kFps);
  rep.fps = o.fps_choices[std::min(o.fps_choices.size() - 1,
                                   static_cast<std::size_t>(fps_rng.uniform() * static_cast<double>(o.fps_choices.size())))];
  MotionClip c = resample_from(clean, rep.trimmed_s, rep.fps);
  const int n = c.num_frames();

  Rng root_rng = stream(seed, kRoot);
  if (root_rng.uniform() < o.frozen_root_probability) {
    rep.frozen_root = true;
    const bool home = root_rng.uniform() < o.frozen_root_home_fraction;
    rep.frozen_root_at = home ? "home" : "first_frame";
    const Eigen::Vector3d p = home ? spec.home_root_pos : c.root_pos.front();
    const Eigen::Quaterniond r = home ? spec.home_root_quat.normalized() : c.root_quat.front();
    std::fill(c.root_pos.begin(), c.root_pos.end(), p);
    std::fill(c.root_quat.begin(), c.root_quat.end(), r);
  }

  const std::array<Leg, 2> legs = legs_of(spec);
  const std::vector<int> rows = leg_rows(legs);
  Rng leg_rng = stream(seed, kLegs);
  if (leg_rng.uniform() < o.leg_motion_probability && !rows.empty()) {
    rep.leg_motion = true;
    rep.target_foot_slide_m = leg_rng.uniform(o.foot_slide_min_m, o.foot_slide_max_m);
    const Eigen::MatrixXd signal = leg_signal(c, legs, leg_rng, o);
    const Eigen::MatrixXd base = c.q;
    auto with_scale = [&](double s) {
      c.q = base + s * signal;
      clamp_to_limits(c.q, spec, rows);
      return measure_foot_excursion(c, robot);
    };
    // The largest scale whose slide stays at the target and lift under the cap (both grow with
    // the scale; bisection).
    double lo = 0, hi = 1.5;
    const FootExcursion top = with_scale(hi);
    if (top.slide_m <= rep.target_foot_slide_m && top.lift_m <= o.foot_lift_max_m) {
      lo = hi;
    } else {
      for (int it = 0; it < 20; ++it) {
        const double mid = 0.5 * (lo + hi);
        const FootExcursion e = with_scale(mid);
        (e.slide_m <= rep.target_foot_slide_m && e.lift_m <= o.foot_lift_max_m ? lo : hi) = mid;
      }
    }
    rep.leg_scale = lo;
    with_scale(lo);
  }

  Rng jit_rng = stream(seed, kJitter);
  if (jit_rng.uniform() < o.jitter_probability && !rows.empty()) {
    rep.jitter = true;
    rep.jitter_rad = jit_rng.uniform(o.jitter_min_rad, o.jitter_max_rad);
    for (int k = 0; k < n; ++k)
      for (int j : rows) c.q(j, k) += rep.jitter_rad * jit_rng.normal();
    clamp_to_limits(c.q, spec, rows);
  }

  Rng os_rng = stream(seed, kOvershoot);
  if (os_rng.uniform() < o.overshoot_probability) {
    // Joints that come within 0.6 rad of a limit: where and on which side they are closest.
    struct Near { int joint, frame; double dist, sign; };
    std::vector<Near> cand;
    for (int j = 0; j < spec.num_joints(); ++j) {
      const auto& js = spec.joints[static_cast<std::size_t>(j)];
      Near best{j, 0, 1e9, 1};
      for (int k = 0; k < n; ++k) {
        if (js.upper - c.q(j, k) < best.dist) best = {j, k, js.upper - c.q(j, k), 1};
        if (c.q(j, k) - js.lower < best.dist) best = {j, k, c.q(j, k) - js.lower, -1};
      }
      if (best.dist <= 0.6) cand.push_back(best);
    }
    const int want = 1 + static_cast<int>(os_rng.uniform() * 3);
    for (int m = 0; m < want && !cand.empty(); ++m) {
      const std::size_t pick = std::min(cand.size() - 1, static_cast<std::size_t>(os_rng.uniform() * static_cast<double>(cand.size())));
      const Near nr = cand[pick];
      cand.erase(cand.begin() + static_cast<std::ptrdiff_t>(pick));
      const double over = os_rng.uniform(o.overshoot_min_rad, o.overshoot_max_rad);
      const double width = os_rng.uniform(0.3, 1.5), centre = nr.frame / c.fps;
      const double amp = std::max(0.0, nr.dist) + over;
      for (int k = 0; k < n; ++k) {
        const double v = c.q(nr.joint, k) + nr.sign * amp * bump(k / c.fps, centre, width);
        c.q(nr.joint, k) = std::clamp(v, -kMaxMotionJoint + 1e-9, kMaxMotionJoint - 1e-9);
      }
      rep.overshoot = true;
      rep.overshoot_joints.push_back(spec.joints[static_cast<std::size_t>(nr.joint)].name);
    }
  }

  for (int j = 0; j < spec.num_joints(); ++j) {
    const auto& js = spec.joints[static_cast<std::size_t>(j)];
    rep.max_overshoot_rad = std::max({rep.max_overshoot_rad, c.q.row(j).maxCoeff() - js.upper, js.lower - c.q.row(j).minCoeff()});
  }
  const FootExcursion e = measure_foot_excursion(c, robot);
  rep.max_foot_slide_m = e.slide_m;
  rep.max_foot_lift_m = e.lift_m;
  rep.duration_s = c.duration();
  rep.frames = c.num_frames();
  out.clip = std::move(c);
  return out;
}

}  // namespace hdc::sim
