// motion_artifacts.h — "retargeting artifacts": a clean generated motion (motion_gen.h, feasible
// by construction) turned into the kind of raw reference that retargeted human mocap (PHC /
// OmniH2O motion libraries, LAFAN1 H1 CSVs) really is, so that training data holds references
// the oracle's reference conditioner has to make trackable.
//
// Measured on AMASS punch clips retargeted to the H1: the root frozen at standing height with
// identity rotation while the legs keep the human's leg motion (the reference feet slide
// 0.15–0.64 m and lift up to 0.56 m), start poses far from home, 2.5–5 s at 30 fps with no
// fade-in. Each artifact below is drawn per motion with its probability; magnitudes are uniform
// in the ranges given (the defaults of MotionArtifactOptions). They are applied in this order:
//
//   abrupt start   drop the first 0.5–3 s (the generator's fade-in from home), so the clip starts
//                  mid-motion and off home; at least min_seconds are kept.
//   frame rate     resample to one of 24, 30, 60, 120 fps (uniform): linear for the root
//                  position and joints, slerp for the quaternion. Always drawn.
//   frozen root    the root position and orientation held for the whole clip, at the clip's first
//                  frame (half the time) or at the spec's home pose (standing height, identity).
//   leg motion     leg motion the pelvis does not support: per leg, swings (two sines of 0.3–2 Hz
//                  on hip yaw/roll/pitch, knee, ankle), 1–4 stepping bumps (hip pitch + knee
//                  flexion, 0.4–1 s) and a slow drift (hip yaw/roll/pitch ramp), added to the
//                  clean legs and kept inside the joint limits. One overall scale is fitted so
//                  that, by FK of the final clip, the worst foot slides a target drawn in
//                  0.1–0.6 m and lifts at most 0.5 m.
//   jitter         white noise of σ 0.005–0.03 rad on every leg joint, every frame.
//   overshoot      1–3 joints (those that come within 0.6 rad of a limit) pushed past their spec
//                  limit by 0.02–0.15 rad with a raised-cosine bump of 0.3–1.5 s where they are
//                  closest to it. Always within ±kMaxMotionJoint, so the CSV stays readable.
//
// Foot slide and lift are measured on the result with hdc's FK (the spec's feet, sole centre):
// slide = the largest horizontal distance of a sole from its first-frame position, lift = the
// largest rise of a sole above its lowest height, worst foot over the clip.
//
// Deterministic: the same clip, robot and seed give the same result bit for bit.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hdc/kinematics.h"
#include "hdc/motion.h"

namespace hdc::sim {

struct MotionArtifactOptions {
  double trim_probability = 0.7;
  double trim_min_s = 0.5, trim_max_s = 3.0;
  double min_seconds = 2.0;  // a trimmed clip keeps at least this much (no trim when shorter)
  std::vector<double> fps_choices = {24, 30, 60, 120};
  double frozen_root_probability = 0.8;
  double frozen_root_home_fraction = 0.5;  // of the frozen roots: at home (else at the first frame)
  double leg_motion_probability = 0.8;
  double leg_freq_min_hz = 0.3, leg_freq_max_hz = 2.0;
  double foot_slide_min_m = 0.1, foot_slide_max_m = 0.6;  // the target slide is drawn in here
  double foot_lift_max_m = 0.5;
  double jitter_probability = 0.5;
  double jitter_min_rad = 0.005, jitter_max_rad = 0.03;
  double overshoot_probability = 0.3;
  double overshoot_min_rad = 0.02, overshoot_max_rad = 0.15;
  // Every probability in [0, 1], every range ordered and non-negative, overshoot_max_rad ≤ 0.5,
  // fps choices in [1, 10000]; throws hdc::Error(InvalidArgument) naming the field.
  void validate() const;
};

// What was applied (for the manifest). Fields of an artifact that was not drawn stay at zero.
struct MotionArtifactReport {
  double trimmed_s = 0;          // dropped from the start
  double source_fps = 0, fps = 0;
  bool frozen_root = false;
  std::string frozen_root_at;    // "first_frame" or "home" when frozen
  bool leg_motion = false;
  double leg_scale = 0;          // the fitted overall scale of the leg signals
  double target_foot_slide_m = 0;
  bool jitter = false;
  double jitter_rad = 0;
  bool overshoot = false;
  std::vector<std::string> overshoot_joints;
  double max_overshoot_rad = 0;  // measured: the largest excess over a spec limit, any joint
  double max_foot_slide_m = 0;   // measured by FK on the result (see above)
  double max_foot_lift_m = 0;
  double duration_s = 0;
  int frames = 0;
};

struct ArtifactMotion {
  MotionClip clip;
  MotionArtifactReport report;
};

// `clean` in the LAFAN1 H1 schema (root pose + joints in spec order; at least two frames); the
// robot's spec needs a "feet" section. Throws hdc::Error(InvalidArgument) for a bad clip, options
// or a spec without feet.
ArtifactMotion apply_motion_artifacts(const MotionClip& clean, const std::shared_ptr<const RobotModel>& robot, uint64_t seed,
                                      const MotionArtifactOptions& options = {});

// The worst foot slide and lift of a clip by FK (as defined above), e.g. of a clean motion.
struct FootExcursion {
  double slide_m = 0, lift_m = 0;
};
FootExcursion measure_foot_excursion(const MotionClip& clip, const std::shared_ptr<const RobotModel>& robot);

// `clip` resampled to `fps` (frames k / fps up to its duration): linear for the root position
// and joints, slerp for the quaternion.
MotionClip resample_clip(const MotionClip& clip, double fps);

}  // namespace hdc::sim
