// motion_gen.cpp — see motion_gen.h. Families first, then the per-frame validity solver.
#include "motion_gen.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <sstream>

#include <Eigen/Dense>

#include "hdc/error.h"
#include "hdc/input_file.h"
#include "hdc/rng.h"

namespace hdc::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;

double clamp01(double x) { return std::min(1.0, std::max(0.0, x)); }
// Quintic smoothstep: zero velocity and acceleration at both ends.
double smooth(double x) {
  x = clamp01(x);
  return x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
}
// A smooth pulse of width `duty` (fraction of a period) at the start of every period.
double pulse(double phase, double duty) {
  double f = phase - std::floor(phase);
  if (f >= duty) return 0.0;
  const double s = std::sin(kPi * f / duty);
  return s * s;
}

// One arm in side-independent terms: abd and yaw are "outward" for either side, so the right
// arm's joint values are (pitch, -abd, -yaw, elbow).
struct Arm {
  double pitch = 0, abd = 0, yaw = 0, elbow = 0;
};
Arm arm(double p, double a, double y, double e) { return Arm{p, a, y, e}; }
Arm lerp(const Arm& a, const Arm& b, double w) {
  return Arm{a.pitch + w * (b.pitch - a.pitch), a.abd + w * (b.abd - a.abd), a.yaw + w * (b.yaw - a.yaw),
             a.elbow + w * (b.elbow - a.elbow)};
}

// Upper body + pelvis posture. The zero Pose is the home pose.
struct Pose {
  double torso = 0;  // waist yaw
  Arm left, right;
  double dz = 0;     // pelvis height change [m] (≤ 0: knees bend)
  double pitch = 0;  // pelvis forward lean [rad]
  double dx = 0;     // pelvis fore/aft shift [m]
  double roll = 0;   // pelvis side lean [rad] (small: the H1 has no ankle roll)
  double yaw = 0;    // pelvis twist [rad] (small)
};
Pose lerp(const Pose& a, const Pose& b, double w) {
  Pose p;
  p.torso = a.torso + w * (b.torso - a.torso);
  p.left = lerp(a.left, b.left, w);
  p.right = lerp(a.right, b.right, w);
  p.dz = a.dz + w * (b.dz - a.dz);
  p.pitch = a.pitch + w * (b.pitch - a.pitch);
  p.dx = a.dx + w * (b.dx - a.dx);
  p.roll = a.roll + w * (b.roll - a.roll);
  p.yaw = a.yaw + w * (b.yaw - a.yaw);
  return p;
}
Pose mirrored(Pose p) {
  std::swap(p.left, p.right);
  p.torso = -p.torso;
  p.roll = -p.roll;
  p.yaw = -p.yaw;
  return p;
}

// Draws a family's parameters and records them for the manifest. Tempo parameters use the
// split's band of [0, 1): train [0, 0.4) ∪ [0.6, 1), val [0.4, 0.6), holdout all of it.
class Draw {
 public:
  Draw(Rng& rng, MotionSplit split, std::vector<std::pair<std::string, double>>& out)
      : rng_(rng), split_(split), out_(out) {}
  double u(const char* name, double lo, double hi) { return record(name, rng_.uniform(lo, hi)); }
  bool coin(const char* name, double p) { return record(name, rng_.uniform() < p ? 1.0 : 0.0) > 0.5; }
  double tempo(const char* name, double lo, double hi) {
    double v = rng_.uniform();
    if (split_ == MotionSplit::Train) {
      v *= 0.8;
      if (v >= 0.4) v += 0.2;
    } else if (split_ == MotionSplit::Val) {
      v = 0.4 + 0.2 * v;
    }
    return record(name, lo + v * (hi - lo));
  }
  Rng& rng() { return rng_; }

 private:
  double record(const char* name, double v) {
    out_.emplace_back(name, v);
    return v;
  }
  Rng& rng_;
  MotionSplit split_;
  std::vector<std::pair<std::string, double>>& out_;
};

using PoseFn = std::function<Pose(double)>;

Arm relaxed_arm(Draw& d, const char* prefix) {
  const std::string p(prefix);
  return arm(d.u((p + "_pitch").c_str(), -0.15, 0.2), d.u((p + "_abd").c_str(), 0.12, 0.3), 0.0,
             d.u((p + "_elbow").c_str(), 0.3, 1.1));
}

// ---- the families. Each returns the pose as a function of (tempo-scaled) time.

// Straight punches from a guard: `punch` at 0.4–0.8 Hz per arm, `jab` (opt-in) at the 1–2 Hz of
// real boxing mocap with a shorter snap and a wider twist. The same draws in the same order.
struct PunchRanges {
  double f_lo, f_hi, duty_lo, duty_hi, twist_lo, twist_hi;
};
PoseFn punches(Draw& d, const PunchRanges& r) {
  const double f = d.tempo("freq_hz", r.f_lo, r.f_hi);  // punches per second per arm
  const double duty = d.u("duty", r.duty_lo, r.duty_hi);
  const double phase = d.u("phase", 0, 1);
  const Arm guard = arm(d.u("guard_pitch", -0.6, -0.3), 0.2, 0.0, d.u("guard_elbow", -1.0, -0.7));
  const Arm ext = arm(d.u("reach_pitch", -1.65, -1.15), d.u("reach_abd", 0.0, 0.2), 0.0, d.u("reach_elbow", 1.1, 1.4));
  const double twist = d.u("twist", r.twist_lo, r.twist_hi);
  const double knees = d.u("knees_m", -0.06, -0.01);
  const double lean = d.u("lean", 0.0, 0.1);
  const bool doubles = d.coin("doubles", 0.3);  // left-left-right-right instead of alternating
  return [=](double t) {
    // Pulses at twice the per-arm rate; alternate L R L R, or doubles L L R R.
    const double g = 2.0 * (f * t + phase);
    const auto k = static_cast<long long>(std::floor(g));
    const double c = pulse(g, std::min(0.95, 2.0 * duty));
    const bool right = doubles ? ((k / 2) & 1) != 0 : (k & 1) != 0;
    const double pl = right ? 0.0 : c, pr = right ? c : 0.0;
    Pose p;
    p.left = lerp(guard, ext, pl);
    p.right = lerp(guard, ext, pr);
    p.torso = twist * (pr - pl);
    p.dz = knees;
    p.pitch = lean;
    return p;
  };
}
PoseFn family_punch(Draw& d) { return punches(d, {0.4, 0.8, 0.45, 0.6, 0.1, 0.3}); }
PoseFn family_jab(Draw& d) { return punches(d, {1.0, 2.0, 0.3, 0.5, 0.2, 0.45}); }

PoseFn family_wave(Draw& d) {
  const double f = d.tempo("freq_hz", 0.8, 1.8);
  const Arm up = arm(d.u("pitch", -0.9, -0.2), d.u("abd", 1.1, 1.5), d.u("yaw", 1.1, 1.5), d.u("elbow", -0.5, -0.1));
  const double amp = d.u("elbow_amp", 0.25, 0.5);
  const bool both = d.coin("both_arms", 0.25);
  const Arm rest = relaxed_arm(d, "rest");
  const double sway = d.u("sway", 0.0, 0.12);
  const double phase = d.u("phase", 0, 1);
  return [=](double t) {
    const double s = std::sin(kTwoPi * (f * t + phase));
    Pose p;
    p.left = up;
    p.left.elbow += amp * s;
    if (both) {
      p.right = up;
      p.right.elbow -= amp * s;
    } else {
      p.right = rest;
    }
    p.torso = sway * std::sin(kTwoPi * (0.5 * f * t + phase));
    return p;
  };
}

PoseFn family_drum(Draw& d) {
  const double f = d.tempo("freq_hz", 1.2, 2.8);
  const Arm base = arm(d.u("pitch", -0.8, -0.4), d.u("abd", 0.15, 0.35), d.u("yaw", -0.3, 0.1), d.u("elbow", -0.6, -0.1));
  const double amp = d.u("elbow_amp", 0.25, 0.45);
  const bool unison = d.coin("unison", 0.3);
  const double drums = d.u("drum_spread", 0.0, 0.2);  // moving between drums every 4 beats
  const double bounce = d.u("bounce_m", 0.0, 0.02);
  const double phase = d.u("phase", 0, 1);
  return [=](double t) {
    const double ph = kTwoPi * (f * t + phase);
    Pose p;
    p.left = base;
    p.right = base;
    p.left.elbow += amp * std::sin(ph);
    p.right.elbow += amp * std::sin(unison ? ph : ph + kPi);
    const double spread = drums * std::sin(ph / 8.0);
    p.left.abd += spread;
    p.right.abd -= spread;
    p.torso = -0.5 * spread;
    p.dz = -0.02 - bounce * (1.0 + std::sin(2.0 * ph)) * 0.5;
    return p;
  };
}

PoseFn family_wipe(Draw& d) {
  const double f = d.tempo("freq_hz", 0.3, 0.9);
  const double cp = d.u("pitch", -1.8, -1.2), ca = d.u("abd", 0.2, 0.6), ce = d.u("elbow", 0.3, 0.8);
  const double rp = d.u("radius_pitch", 0.2, 0.45), ra = d.u("radius_abd", 0.15, 0.35);
  const double dir = d.coin("clockwise", 0.5) ? 1.0 : -1.0;
  const Arm rest = relaxed_arm(d, "rest");
  const double reach_lean = d.u("lean", 0.0, 0.12);
  const double phase = d.u("phase", 0, 1);
  return [=](double t) {
    const double ph = kTwoPi * (f * t + phase);
    Pose p;
    p.left = arm(cp + rp * std::sin(ph), ca + dir * ra * std::cos(ph), 0.0, ce + 0.2 * std::cos(ph));
    p.right = rest;
    p.torso = 0.1 * dir * std::cos(ph);
    p.pitch = reach_lean;
    return p;
  };
}

PoseFn family_violin(Draw& d) {
  const double f = d.tempo("freq_hz", 0.25, 0.7);  // bow strokes: one up + one down per period
  const Arm hold = arm(d.u("hold_pitch", -1.4, -1.0), d.u("hold_abd", 0.4, 0.7), d.u("hold_yaw", -0.5, -0.2),
                       d.u("hold_elbow", -0.9, -0.5));
  const Arm bow = arm(d.u("bow_pitch", -1.0, -0.6), d.u("bow_abd", 0.3, 0.6), d.u("bow_yaw", -0.5, -0.2),
                      d.u("bow_elbow", -0.1, 0.3));
  const double ya = d.u("bow_yaw_amp", 0.25, 0.45), ea = d.u("bow_elbow_amp", 0.3, 0.55);
  const double sway = d.u("sway", 0.0, 0.1);
  const double phase = d.u("phase", 0, 1);
  return [=](double t) {
    const double ph = kTwoPi * (f * t + phase);
    // A flattened sine: strokes at near-constant bow speed, smooth turnarounds.
    const double s = std::tanh(2.0 * std::sin(ph)) / std::tanh(2.0);
    Pose p;
    p.left = hold;
    p.right = bow;
    p.right.yaw += ya * s;
    p.right.elbow += ea * s;
    p.torso = sway * std::sin(0.5 * ph);
    p.pitch = 0.5 * sway * std::sin(0.5 * ph + 1.0);
    return p;
  };
}

PoseFn family_reach(Draw& d) {
  const double hold_s = d.u("hold_s", 0.2, 1.0);
  const double move_s = 1.0 / d.tempo("moves_per_s", 0.4, 0.9);
  // Waypoints for up to 60 s of motion (tempo only slows it down).
  struct Way {
    Pose p;
  };
  std::vector<Way> way;
  Rng& r = d.rng();
  const int n = static_cast<int>(std::ceil(70.0 / (hold_s + move_s))) + 2;
  const double both_p = d.u("both_arms_p", 0.2, 0.6);
  for (int i = 0; i < n; ++i) {
    Pose p;
    auto target = [&r]() {
      return arm(r.uniform(-2.5, -0.3), r.uniform(0.0, 1.2), r.uniform(-0.4, 0.8), r.uniform(-0.3, 1.4));
    };
    auto rest = [&r]() { return arm(r.uniform(-0.15, 0.2), r.uniform(0.12, 0.3), 0.0, r.uniform(0.3, 1.1)); };
    const bool left_first = r.uniform() < 0.5;
    const bool both = r.uniform() < both_p;
    p.left = (left_first || both) ? target() : rest();
    p.right = (!left_first || both) ? target() : rest();
    p.torso = r.uniform(-0.5, 0.5);
    p.pitch = r.uniform(0.0, 0.25);
    p.dz = r.uniform(-0.1, 0.0);
    way.push_back(Way{p});
  }
  way.front().p = Pose{};
  return [=](double t) {
    const double period = hold_s + move_s;
    const double k = std::max(0.0, t) / period;
    const auto i = std::min(static_cast<std::size_t>(k), way.size() - 2);
    const double local = (k - static_cast<double>(i)) * period;
    return lerp(way[i].p, way[i + 1].p, smooth((local - hold_s) / move_s));
  };
}

PoseFn family_clap(Draw& d) {
  const double f = d.tempo("freq_hz", 0.7, 1.8);
  const double pitch = d.u("pitch", -1.5, -1.0), elbow = d.u("elbow", 0.5, 1.1);
  const double open = d.u("abd_open", 0.5, 0.9), closed = d.u("abd_closed", 0.0, 0.15);
  const double yaw_closed = d.u("yaw_closed", -0.6, -0.3);
  const double duty = d.u("duty", 0.5, 0.8);
  const double phase = d.u("phase", 0, 1);
  return [=](double t) {
    const double c = pulse(f * t + phase, duty);
    Pose p;
    p.left = arm(pitch, open + c * (closed - open), c * yaw_closed, elbow);
    p.right = p.left;
    return p;
  };
}

PoseFn family_swim(Draw& d) {
  const double f = d.tempo("freq_hz", 0.25, 0.6);
  const bool breast = d.coin("breaststroke", 0.4);
  const double a = d.u("amp", 0.7, 1.0);
  const double phase = d.u("phase", 0, 1);
  return [=](double t) {
    const double ph = kTwoPi * (f * t + phase);
    Pose p;
    if (breast) {
      const double s = std::sin(ph);
      p.left = arm(-1.5 - 0.3 * a * s, 0.2 + 0.6 * a * (1 + s) * 0.5, -0.3 * s, 0.6 + 0.5 * std::cos(ph));
      p.right = p.left;
      p.dz = -0.03 * (1 + s) * 0.5;
      p.pitch = 0.08 * (1 + s) * 0.5;
    } else {
      auto stroke = [&](double x) {
        return arm(-1.3 - 1.15 * a * std::sin(x), 0.25 + 0.2 * (1 - std::cos(x)), 0.0, 0.9 + 0.4 * std::cos(x));
      };
      p.left = stroke(ph);
      p.right = stroke(ph + kPi);
      p.torso = 0.25 * a * std::sin(ph);
      p.pitch = 0.1;
    }
    return p;
  };
}

PoseFn family_twist(Draw& d) {
  const double f = d.tempo("freq_hz", 0.15, 0.5);
  const double amp = d.u("torso_amp", 0.4, 1.0);
  const double abd = d.u("abd", 0.2, 1.2), elbow = d.u("elbow", 0.0, 1.2), swing = d.u("arm_swing", 0.0, 0.4);
  const double lag = d.u("arm_lag", 0.0, 1.0);
  const double phase = d.u("phase", 0, 1);
  return [=](double t) {
    const double ph = kTwoPi * (f * t + phase);
    Pose p;
    p.torso = amp * std::sin(ph);
    p.left = arm(-0.2 - swing * std::sin(ph - lag), abd, 0.0, elbow);
    p.right = arm(-0.2 + swing * std::sin(ph - lag), abd, 0.0, elbow);
    p.yaw = 0.04 * std::sin(ph);
    return p;
  };
}

PoseFn family_squat(Draw& d) {
  const double f = d.tempo("freq_hz", 0.12, 0.35);
  const double depth = d.u("depth_m", 0.06, 0.2);
  const double lean = d.u("lean_per_m", 0.5, 1.5);
  const int arms = static_cast<int>(std::floor(d.u("arms_style", 0, 3)));  // 0 forward, 1 relaxed, 2 hips
  const Arm rest = relaxed_arm(d, "rest");
  const double phase = d.u("phase", 0, 1);
  return [=](double t) {
    // Squeezed cosine: short pauses at the top and the bottom.
    const double c = std::cos(kTwoPi * (f * t + phase));
    const double s = smooth(0.5 - 0.6 * c);
    Pose p;
    p.dz = -depth * s;
    p.pitch = lean * depth * s;
    if (arms == 0) {
      p.left = p.right = lerp(rest, arm(-1.4, 0.15, 0.0, 1.2), s);
    } else if (arms == 1) {
      p.left = p.right = rest;
    } else {
      p.left = p.right = arm(0.1, 0.45, -0.3, -0.6);
    }
    return p;
  };
}

PoseFn family_lean(Draw& d) {
  // Sums of two slow sines per channel: pelvis lean, fore/aft shift, side lean, twist, height.
  struct Ch {
    double a1, f1, p1, a2, f2, p2;
  };
  Rng& r = d.rng();
  const double fscale = d.tempo("freq_scale", 0.7, 1.3);
  auto ch = [&](double amp) {
    return Ch{amp * r.uniform(0.5, 1.0), fscale * r.uniform(0.08, 0.3), r.uniform(0, kTwoPi),
              amp * r.uniform(0.0, 0.5), fscale * r.uniform(0.08, 0.3), r.uniform(0, kTwoPi)};
  };
  const Ch pitch = ch(d.u("pitch_amp", 0.05, 0.25)), dx = ch(d.u("shift_amp_m", 0.0, 0.03)),
           roll = ch(d.u("roll_amp", 0.0, 0.08)), yaw = ch(d.u("yaw_amp", 0.0, 0.1)),
           dz = ch(d.u("height_amp_m", 0.0, 0.04));
  const bool arms_out = d.coin("arms_out", 0.4);
  const Arm rest = relaxed_arm(d, "rest");
  auto val = [](const Ch& c, double t) {
    return c.a1 * std::sin(kTwoPi * c.f1 * t + c.p1) + c.a2 * std::sin(kTwoPi * c.f2 * t + c.p2);
  };
  return [=](double t) {
    Pose p;
    p.pitch = val(pitch, t);
    p.dx = val(dx, t);
    p.roll = val(roll, t);
    p.yaw = val(yaw, t);
    p.dz = -std::abs(val(dz, t));
    p.left = p.right = arms_out ? arm(-0.3, 0.9, 0.0, 1.2) : rest;
    p.left.pitch -= 0.6 * p.pitch;  // counter-swing the arms against the lean
    p.right.pitch -= 0.6 * p.pitch;
    return p;
  };
}

PoseFn family_circles(Draw& d) {
  const bool big = d.coin("big", 0.4);
  const double f = big ? d.tempo("freq_hz", 0.2, 0.45) : d.tempo("freq_hz", 0.3, 0.8);
  const double r = big ? d.u("radius", 0.7, 1.1) : d.u("radius", 0.2, 0.45);
  const double c_pitch = big ? -1.3 : d.u("pitch", -0.4, 0.0);
  const double c_abd = big ? 0.45 : d.u("abd", 1.2, 1.5);
  const double dir = d.coin("forward", 0.5) ? 1.0 : -1.0;
  const bool opposite = d.coin("opposite_phase", 0.3);
  const double phase = d.u("phase", 0, 1);
  return [=](double t) {
    const double ph = kTwoPi * (f * t + phase);
    auto circle = [&](double x) {
      return arm(c_pitch + r * std::sin(x), c_abd + (big ? 0.3 : r) * dir * std::cos(x), 0.0, 1.3);
    };
    Pose p;
    p.left = circle(ph);
    p.right = circle(opposite ? ph + kPi : ph);
    return p;
  };
}

struct FamilyDef {
  const char* name;
  PoseFn (*make)(Draw&);
};
const FamilyDef kFamilies[] = {
    {"punch", family_punch},   {"wave", family_wave},   {"drum", family_drum},   {"wipe", family_wipe},
    {"violin", family_violin}, {"reach", family_reach}, {"clap", family_clap},   {"swim", family_swim},
    {"twist", family_twist},   {"squat", family_squat}, {"lean", family_lean},   {"circles", family_circles},
    {"jab", family_jab},
};

const FamilyDef& find_family(const std::string& name) {
  for (const auto& f : kFamilies)
    if (name == f.name) return f;
  std::string all;
  for (const auto& f : kFamilies) all += std::string(all.empty() ? "" : ", ") + f.name;
  throw Error(Status::InvalidArgument, "unknown motion family '" + name + "' (known: " + all + ")");
}

uint64_t mix(uint64_t a, uint64_t b) {
  uint64_t z = a + 0x9E3779B97F4A7C15ull * (b + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}



// ---- generation stages

// A motion's plan: duration, segments (family, time span, drawn parameters) and their pose
// functions; drawn once per motion, fixed across attempts.
struct MotionPlan {
  double duration = 0;
  std::vector<double> cuts;  // segment boundaries, 0 .. duration
  std::vector<PoseFn> fns;
  std::vector<MotionSegment> segments;

  // The planned pose at time t with the tempo scale, cross-faded across the cuts.
  Pose at(double t, double tempo, double forward_shift) const {
    constexpr double xfade = 1.5;
    std::size_t s = 0;
    while (s + 1 < fns.size() && t >= cuts[s + 1]) ++s;
    Pose p = fns[s](t * tempo);
    // Cross-fade over [cut - xfade/2, cut + xfade/2] with one weight on both sides of the cut.
    if (s + 1 < fns.size() && t > cuts[s + 1] - 0.5 * xfade)
      p = lerp(p, fns[s + 1](t * tempo), smooth((t - (cuts[s + 1] - 0.5 * xfade)) / xfade));
    else if (s > 0 && t < cuts[s] + 0.5 * xfade)
      p = lerp(fns[s - 1](t * tempo), p, smooth((t - (cuts[s] - 0.5 * xfade)) / xfade));
    p.dx += forward_shift;
    return p;
  }
};

// Draws the plan: the duration, the number of segments and their lengths, then per segment its
// family (the first cycles through `families` by index), its parameters and a mirror coin.
MotionPlan plan_motion(Rng& rng, MotionSplit split, int index, const std::vector<std::string>& families,
                       const MotionGenOptions& opt) {
  MotionPlan plan;
  plan.duration = std::round(rng.uniform(opt.min_seconds, opt.max_seconds) * opt.fps) / opt.fps;
  const double D = plan.duration;
  int nseg = 1 + static_cast<int>(std::floor(D / 20.0 * rng.uniform(0.5, 1.5)));
  nseg = std::max(1, std::min(nseg, std::max(1, static_cast<int>(D / 6.0))));
  plan.cuts = {0.0};
  {
    std::vector<double> w(static_cast<std::size_t>(nseg));
    double sum = 0;
    for (auto& x : w) sum += (x = rng.uniform(0.6, 1.4));
    double acc = 0;
    for (int s = 0; s < nseg; ++s) plan.cuts.push_back(acc += D * w[static_cast<std::size_t>(s)] / sum);
    plan.cuts.back() = D;
  }
  for (int s = 0; s < nseg; ++s) {
    MotionSegment seg;
    // The first segment cycles through the families (balanced sets); later ones are random.
    seg.family = families[s == 0 ? static_cast<std::size_t>(index) % families.size()
                                 : static_cast<std::size_t>(rng.next_u64() % families.size())];
    seg.start = plan.cuts[static_cast<std::size_t>(s)];
    seg.end = plan.cuts[static_cast<std::size_t>(s) + 1];
    Draw draw(rng, split, seg.params);
    PoseFn fn = find_family(seg.family).make(draw);
    const bool mirror = draw.coin("mirror", 0.5);
    if (mirror) fn = [fn](double t) { return mirrored(fn(t)); };
    plan.fns.push_back(std::move(fn));
    plan.segments.push_back(std::move(seg));
  }
  return plan;
}

// "<split>_<index, 5 digits>_<family>+<family>..." (each family once, in order of appearance).
std::string planned_motion_name(MotionSplit split, int index, const std::vector<MotionSegment>& segments) {
  std::ostringstream name;
  name << motion_split_name(split) << "_";
  name.width(5);
  name.fill('0');
  name << index;
  std::string fam;
  for (const auto& s : segments)
    if (fam.find(s.family) == std::string::npos) fam += (fam.empty() ? "" : "+") + s.family;
  return name.str() + "_" + fam;
}

// The planned poses of an attempt at 1 / fps: faded in from and out to the home pose (hold, then
// ramp) and scaled by the attempt's amplitude.
std::vector<Pose> attempt_poses(const MotionPlan& plan, const MotionGenOptions& opt, int N, double amp, double tempo) {
  constexpr double hold = 0.3, ramp = 1.5;
  const double D = plan.duration;
  std::vector<Pose> poses(static_cast<std::size_t>(N));
  for (int k = 0; k < N; ++k) {
    const double t = k / opt.fps;
    const double env = smooth((t - hold) / ramp) * smooth((D - hold - t) / ramp);
    poses[static_cast<std::size_t>(k)] = lerp(Pose{}, plan.at(t, tempo, opt.forward_shift), env * amp);
  }
  return poses;
}

// One attempt's frames: the solved poses, their CoM, the corrections applied so far (arm
// abduction per side, pelvis shift) and those the last pass found needed.
struct AttemptFrames {
  int N = 0;
  std::vector<double> abd_corr[2], dx_corr;
  std::vector<Eigen::Vector3d> root_pos;
  std::vector<Eigen::Quaterniond> root_quat;
  Eigen::MatrixXd q;
  std::vector<Eigen::Vector3d> com;
  std::vector<double> need_abd[2], need_dx;

  AttemptFrames(int frames, int nj) : N(frames) {
    const auto n = static_cast<std::size_t>(N);
    abd_corr[0].assign(n, 0.0);
    abd_corr[1].assign(n, 0.0);
    dx_corr.assign(n, 0.0);
    root_pos.resize(n);
    root_quat.resize(n);
    q.resize(nj, N);
    com.resize(n);
    need_abd[0].resize(n);
    need_abd[1].resize(n);
    need_dx.resize(n);
  }
};

// Dynamic balance after a pass: the cart-table ZMP from the CoM acceleration, and the smallest
// CoM and ZMP margins; raises need_dx where the ZMP is too close to the polygon's front or back.
// True when a correction is needed.
bool check_zmp(AttemptFrames& f, MotionQuality& Q, const SupportPolygon& polygon, const MotionGenOptions& opt,
               double ground_z) {
  bool any_need = false;
  const int N = f.N;
  Q.min_com_margin_m = Q.min_zmp_margin_m = std::numeric_limits<double>::infinity();
  for (int k = 0; k < N; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    Q.min_com_margin_m = std::min(Q.min_com_margin_m, polygon.inside_distance(f.com[ks].head<2>()));
    if (k == 0 || k == N - 1) continue;
    const Eigen::Vector2d zmp = cart_table_zmp(f.com[ks - 1], f.com[ks], f.com[ks + 1], opt.fps, ground_z);
    Eigen::Vector2d n;
    const double zm = polygon.inside_distance(zmp, &n);
    Q.min_zmp_margin_m = std::min(Q.min_zmp_margin_m, zm);
    if (zm < opt.zmp_margin && std::abs(n.x()) > 0.5) {
      const double s = -(opt.zmp_margin - zm + 0.002) * (n.x() > 0 ? 1.0 : -1.0) / 0.8;
      if (std::abs(s) > std::abs(f.need_dx[ks])) f.need_dx[ks] = s;
      any_need = true;
    }
  }
  return any_need;
}

// Adds the needed corrections, dilated and smoothed over time (spread), to the applied ones:
// abduction capped at 0.8 rad, the pelvis shift at ±8 cm.
void add_corrections(AttemptFrames& f, const MotionGenOptions& opt) {
  const int w = static_cast<int>(std::lround(0.4 * opt.fps));
  const double sigma = 0.15 * opt.fps;
  for (int s = 0; s < 2; ++s) {
    const auto add = spread(f.need_abd[s], w, sigma);
    for (int k = 0; k < f.N; ++k) {
      double& c = f.abd_corr[s][static_cast<std::size_t>(k)];
      c = std::min(0.8, c + add[static_cast<std::size_t>(k)]);
    }
  }
  const auto add = spread(f.need_dx, w, sigma);
  for (int k = 0; k < f.N; ++k) {
    double& c = f.dx_corr[static_cast<std::size_t>(k)];
    c = std::min(0.08, std::max(-0.08, c + add[static_cast<std::size_t>(k)]));
  }
}

// Joint limits and speeds (central differences) on the final frames.
void check_joints(const Eigen::MatrixXd& q, const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                  const Eigen::VectorXd& vel_limit, double fps, MotionQuality& Q) {
  const int N = static_cast<int>(q.cols()), nj = static_cast<int>(q.rows());
  Q.max_velocity_ratio = 0;
  Q.max_joint_limit_violation = 0;
  for (int k = 0; k < N; ++k)
    for (int j = 0; j < nj; ++j) {
      Q.max_joint_limit_violation = std::max({Q.max_joint_limit_violation, q(j, k) - upper[j], lower[j] - q(j, k)});
      if (k > 0 && k < N - 1) {
        const double v = (q(j, k + 1) - q(j, k - 1)) * 0.5 * fps;
        Q.max_velocity_ratio = std::max(Q.max_velocity_ratio, std::abs(v) / vel_limit[j]);
      }
    }
  Q.max_joint_limit_violation = std::max(0.0, Q.max_joint_limit_violation);
}

// The first failed check, in the order feet, CoM, ZMP, clearance, speed, limits; "" when all pass.
std::string failure_of(const MotionQuality& Q, const MotionGenOptions& opt) {
  std::ostringstream why;
  if (Q.max_foot_error_m > opt.max_foot_error || Q.max_foot_rot_rad > 0.01)
    why << "feet moved " << Q.max_foot_error_m * 1000 << " mm / " << Q.max_foot_rot_rad << " rad";
  else if (Q.min_com_margin_m < opt.com_margin - 1e-3)
    why << "CoM only " << Q.min_com_margin_m * 1000 << " mm inside the support polygon";
  else if (Q.min_zmp_margin_m < opt.zmp_margin - 1e-3)
    why << "ZMP only " << Q.min_zmp_margin_m * 1000 << " mm inside the support polygon";
  else if (Q.min_clearance_m < 0)
    why << "arm penetrates the body by " << -Q.min_clearance_m * 1000 << " mm";
  else if (Q.max_velocity_ratio > opt.velocity_fraction + 1e-9)
    why << "joint speed " << Q.max_velocity_ratio << " of its limit";
  else if (Q.max_joint_limit_violation > 1e-9)
    why << "joint limit exceeded by " << Q.max_joint_limit_violation << " rad";
  return why.str();
}

}  // namespace

MotionSplit parse_motion_split(const std::string& name) {
  if (name == "train") return MotionSplit::Train;
  if (name == "val") return MotionSplit::Val;
  if (name == "holdout") return MotionSplit::Holdout;
  throw Error(Status::InvalidArgument, "unknown split '" + name + "' (train | val | holdout)");
}

const char* motion_split_name(MotionSplit s) noexcept {
  switch (s) {
    case MotionSplit::Train: return "train";
    case MotionSplit::Val: return "val";
    case MotionSplit::Holdout: return "holdout";
  }
  return "?";
}

const std::vector<std::string>& motion_families() {
  static const std::vector<std::string> all = [] {
    std::vector<std::string> v;
    for (const auto& f : kFamilies) v.emplace_back(f.name);
    return v;
  }();
  return all;
}

const std::vector<std::string>& holdout_families() {
  static const std::vector<std::string> h = {"violin", "swim"};
  return h;
}

const std::vector<std::string>& opt_in_families() {
  static const std::vector<std::string> o = {"jab"};
  return o;
}

std::vector<std::string> split_families(MotionSplit split) {
  if (split == MotionSplit::Holdout) return holdout_families();
  auto in = [](const std::vector<std::string>& set, const std::string& f) {
    return std::find(set.begin(), set.end(), f) != set.end();
  };
  std::vector<std::string> v;
  for (const auto& f : motion_families())
    if (!in(holdout_families(), f) && !in(opt_in_families(), f)) v.push_back(f);
  return v;
}

void MotionGenOptions::validate() const {
  auto bad = [](const std::string& what) { throw Error(Status::InvalidArgument, "motion generator: " + what); };
  if (!(fps > 0 && fps <= 1000)) bad("fps must be in (0, 1000]");
  if (!(min_seconds >= 1.0 && max_seconds >= min_seconds && max_seconds <= 600))
    bad("need 1 <= min_seconds <= max_seconds <= 600");
  if (!(com_margin >= 0 && zmp_margin >= -0.05 && clearance >= 0 && clearance <= 0.2)) bad("bad margins");
  if (!(velocity_fraction > 0 && velocity_fraction <= 1)) bad("velocity_fraction must be in (0, 1]");
  if (!(max_attempts >= 1)) bad("max_attempts must be >= 1");
}

// ---- the solver

// The stance solver (stance.h) plus what the families and the clearance check need: the arm
// joints and which body belongs to which arm.
struct MotionGenerator::Impl : StanceSolver {
  Impl(const RobotSpec& spec, const std::string& scene_xml) : StanceSolver(spec, scene_xml) {}
  std::vector<int> arm_of_body;  // 0 left arm, 1 right arm, -1 neither
  int j_torso = -1, j_lsp = -1, j_lsr = -1, j_lsy = -1, j_le = -1, j_rsp = -1, j_rsr = -1, j_rsy = -1, j_re = -1;

  // Arm clearance after forward(): the most each arm intrudes into `clearance` (≥ 0), and the
  // smallest distance seen (capped at clearance).
  void arm_contacts(double clearance, double viol[2], double& min_dist) {
    mj_collision(m, d);
    viol[0] = viol[1] = 0;
    min_dist = clearance;
    for (int i = 0; i < d->ncon; ++i) {
      const mjContact& c = d->contact[i];
      const int b1 = m->geom_bodyid[c.geom1], b2 = m->geom_bodyid[c.geom2];
      if (b1 == 0 || b2 == 0) continue;  // the floor
      const int a1 = arm_of_body[static_cast<std::size_t>(b1)], a2 = arm_of_body[static_cast<std::size_t>(b2)];
      if ((a1 < 0 && a2 < 0) || a1 == a2) continue;  // not an arm, or within one arm
      const double v = clearance - c.dist;
      if (v <= 0) continue;
      min_dist = std::min(min_dist, static_cast<double>(c.dist));
      if (a1 >= 0) viol[a1] = std::max(viol[a1], v);
      if (a2 >= 0) viol[a2] = std::max(viol[a2], v);
    }
  }

  // An arm's joints from its side-independent terms (Arm).
  void set_arm(Eigen::VectorXd& q, const Arm& a, bool left) const {
    const double sgn = left ? 1.0 : -1.0;
    q[left ? j_lsp : j_rsp] = a.pitch;
    q[left ? j_lsr : j_rsr] = sgn * a.abd;
    q[left ? j_lsy : j_rsy] = sgn * a.yaw;
    q[left ? j_le : j_re] = a.elbow;
  }

  // One pass over the frames with the corrections so far: the upper body set and clamped inside
  // its limits, the pelvis posture and legs solved (warm-started from the previous frame), arm
  // clearance and static balance measured. Fills the frames and what they need; true when some
  // frame needs a correction.
  bool solve_pass(const std::vector<Pose>& poses, AttemptFrames& f, MotionQuality& Q, const MotionGenOptions& opt,
                  const SupportPolygon& polygon) {
    Q.max_foot_error_m = Q.max_foot_rot_rad = 0;
    Q.min_clearance_m = opt.clearance;
    set_pose(home_pos, home_quat, home_q);
    bool any_need = false;
    Eigen::VectorXd qk = home_q;
    for (int k = 0; k < f.N; ++k) {
      const auto ks = static_cast<std::size_t>(k);
      Pose p = poses[ks];
      p.left.abd += f.abd_corr[0][ks];
      p.right.abd += f.abd_corr[1][ks];
      p.dx += f.dx_corr[ks];
      // Upper body: set and clamp inside the limits.
      for (int j = 0; j < nj; ++j) qk[j] = is_leg[static_cast<std::size_t>(j)] ? d->qpos[qadr[static_cast<std::size_t>(j)]] : home_q[j];
      qk[j_torso] = p.torso;
      set_arm(qk, p.left, true);
      set_arm(qk, p.right, false);
      for (int j = 0; j < nj; ++j)
        if (!is_leg[static_cast<std::size_t>(j)]) qk[j] = std::min(upper[j] - opt.limit_margin, std::max(lower[j] + opt.limit_margin, qk[j]));
      for (int j = 0; j < nj; ++j)
        if (!is_leg[static_cast<std::size_t>(j)]) d->qpos[qadr[static_cast<std::size_t>(j)]] = qk[j];
      // Pelvis posture, then legs (warm-started from the previous frame).
      const Eigen::Vector3d want_pos = home_pos + Eigen::Vector3d(p.dx, 0.0, p.dz);
      const Eigen::Quaterniond want_quat =
          home_quat * Eigen::Quaterniond(Eigen::AngleAxisd(p.yaw, Eigen::Vector3d::UnitZ()) *
                                         Eigen::AngleAxisd(p.pitch, Eigen::Vector3d::UnitY()) *
                                         Eigen::AngleAxisd(p.roll, Eigen::Vector3d::UnitX()));
      double rot_err = 0;
      const double ferr = solve_legs(want_pos, want_quat, &rot_err);
      Q.max_foot_error_m = std::max(Q.max_foot_error_m, ferr);
      Q.max_foot_rot_rad = std::max(Q.max_foot_rot_rad, rot_err);
      Eigen::VectorXd qcur(nj);
      get_pose(f.root_pos[ks], f.root_quat[ks], qcur);
      f.q.col(k) = qcur;
      f.com[ks] = com();
      // Clearance.
      double viol[2], mind;
      arm_contacts(opt.clearance, viol, mind);
      Q.min_clearance_m = std::min(Q.min_clearance_m, mind);
      for (int s = 0; s < 2; ++s) {
        // About 0.35 m from the shoulder to the intruding point: abduct by the angle it subtends.
        f.need_abd[s][ks] = viol[s] > 0 ? viol[s] / 0.35 + 0.02 : 0.0;
        any_need = any_need || viol[s] > 0;
      }
      // Static balance.
      Eigen::Vector2d n;
      const double margin = polygon.inside_distance(f.com[ks].head<2>(), &n);
      f.need_dx[ks] = 0;
      if (margin < opt.com_margin && std::abs(n.x()) > 0.5) {
        f.need_dx[ks] = -(opt.com_margin - margin + 0.002) * (n.x() > 0 ? 1.0 : -1.0) / 0.8;
        any_need = true;
      }
    }
    return any_need;
  }

  // One attempt at the amplitude and tempo scales: up to 5 passes, each adding the corrections the
  // previous one found needed, then the joint checks. Writes the frames to `clip`.
  MotionQuality run_attempt(const MotionPlan& plan, int attempt, double amp, double tempo, const MotionGenOptions& opt,
                            const SupportPolygon& polygon, MotionClip& clip) {
    MotionQuality Q;
    Q.attempts = attempt;
    Q.amplitude_scale = amp;
    Q.tempo_scale = tempo;
    const int N = static_cast<int>(std::lround(plan.duration * opt.fps)) + 1;
    const std::vector<Pose> poses = attempt_poses(plan, opt, N, amp, tempo);
    AttemptFrames f(N, nj);
    for (int pass = 0; pass < 5; ++pass) {
      bool any_need = solve_pass(poses, f, Q, opt, polygon);
      any_need = check_zmp(f, Q, polygon, opt, ground_z) || any_need;
      if (!any_need) break;
      add_corrections(f, opt);
    }
    check_joints(f.q, lower, upper, vel_limit, opt.fps, Q);
    Q.failure = failure_of(Q, opt);
    Q.ok = Q.failure.empty();
    clip.fps = opt.fps;
    clip.root_pos = f.root_pos;
    clip.root_quat = f.root_quat;
    clip.q = f.q;
    return Q;
  }
};

MotionGenerator::MotionGenerator(const RobotSpec& spec, const std::string& scene_xml, MotionGenOptions options)
    : spec_(spec), opt_(std::move(options)) {
  opt_.validate();
  if (!spec_.has_feet)
    throw Error(Status::InvalidArgument, "motion generator: robot spec '" + spec_.source +
                                             "' has no \"feet\" section (feet.left, feet.right): it plants the feet");
  impl_ = std::make_unique<Impl>(spec_, scene_xml);
  Impl& I = *impl_;
  auto need = [&](const char* name) {
    const int j = spec_.joint_index(name);
    if (j < 0) throw Error(Status::Format, std::string("robot spec has no joint '") + name + "' (motion families drive it)");
    return j;
  };
  I.j_torso = need("torso_joint");
  I.j_lsp = need("left_shoulder_pitch_joint");
  I.j_lsr = need("left_shoulder_roll_joint");
  I.j_lsy = need("left_shoulder_yaw_joint");
  I.j_le = need("left_elbow_joint");
  I.j_rsp = need("right_shoulder_pitch_joint");
  I.j_rsr = need("right_shoulder_roll_joint");
  I.j_rsy = need("right_shoulder_yaw_joint");
  I.j_re = need("right_elbow_joint");
  // Arm subtrees: everything below each shoulder-pitch joint's body.
  I.arm_of_body.assign(static_cast<std::size_t>(I.m->nbody), -1);
  const int arm_root[2] = {I.m->jnt_bodyid[mj_name2id(I.m, mjOBJ_JOINT, "left_shoulder_pitch_joint")],
                           I.m->jnt_bodyid[mj_name2id(I.m, mjOBJ_JOINT, "right_shoulder_pitch_joint")]};
  for (int b = 1; b < I.m->nbody; ++b)
    for (int a = b; a > 0; a = I.m->body_parentid[a])
      for (int s = 0; s < 2; ++s)
        if (a == arm_root[s]) I.arm_of_body[static_cast<std::size_t>(b)] = s;
  // Arm geoms report contacts within the clearance.
  for (int g = 0; g < I.m->ngeom; ++g)
    if (I.arm_of_body[static_cast<std::size_t>(I.m->geom_bodyid[g])] >= 0) I.m->geom_margin[g] = opt_.clearance;
  polygon_ = I.home_polygon;
  const double home_margin = polygon_.inside_distance(I.com().head<2>());
  if (home_margin < opt_.com_margin)
    throw Error(Status::InvalidArgument, "home pose CoM is only " + std::to_string(home_margin) +
                                             " m inside the support polygon (< com_margin)");
}

MotionGenerator::~MotionGenerator() = default;

Eigen::Vector3d MotionGenerator::center_of_mass(const Eigen::Vector3d& root_pos, const Eigen::Quaterniond& root_quat,
                                                const Eigen::VectorXd& q) {
  if (q.size() != spec_.num_joints()) throw Error(Status::Shape, "center_of_mass: q has the wrong size");
  impl_->set_pose(root_pos, root_quat, q);
  impl_->forward();
  return impl_->com();
}

double MotionGenerator::arm_clearance(const Eigen::Vector3d& root_pos, const Eigen::Quaterniond& root_quat,
                                      const Eigen::VectorXd& q) {
  if (q.size() != spec_.num_joints()) throw Error(Status::Shape, "arm_clearance: q has the wrong size");
  impl_->set_pose(root_pos, root_quat, q);
  impl_->forward();
  double viol[2], dist = 0;
  impl_->arm_contacts(opt_.clearance, viol, dist);
  return dist;
}

GeneratedMotion MotionGenerator::generate(uint64_t seed, MotionSplit split, int index,
                                          const std::vector<std::string>& families_in) {
  std::vector<std::string> families = families_in.empty() ? split_families(split) : families_in;
  for (const auto& f : families) find_family(f);  // validates names

  GeneratedMotion out;
  out.split = split;
  out.seed = mix(mix(seed, static_cast<uint64_t>(split) + 17), static_cast<uint64_t>(index));
  Rng rng(out.seed);
  MotionPlan plan = plan_motion(rng, split, index, families, opt_);
  out.duration = plan.duration;
  out.segments = plan.segments;
  out.name = planned_motion_name(split, index, out.segments);

  // Attempts, each smaller and slower than the one before, until every check passes.
  double amp = 1.0, tempo = 1.0;
  for (int attempt = 1; attempt <= opt_.max_attempts; ++attempt) {
    out.quality = impl_->run_attempt(plan, attempt, amp, tempo, opt_, polygon_, out.clip);
    if (out.quality.ok) break;
    amp *= 0.8;
    tempo *= 0.85;
  }
  return out;
}

}  // namespace hdc::sim
