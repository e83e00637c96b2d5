// motion_gen.h — procedural whole-body reference motions for a standing humanoid (the H1).
//
// A motion is a sequence of segments, each one "family" (punch, wave, drum, ...) with random
// amplitudes, tempo and phase, cross-faded into each other and faded in from / out to the home
// pose. Families only drive the upper body (torso yaw, arms) plus a pelvis posture (height,
// lean, small sway). Every frame is then made kinematically valid on the MuJoCo model:
//   - joint limits of the robot spec (upper body clamped with a margin; legs solved within them),
//   - feet planted: pelvis pose and leg joints come from a weighted least-squares IK that keeps
//     both foot bodies at their home pose (hard) and the pelvis near the posture (soft),
//   - arm clearance: arm geoms keep `clearance` away from the torso, head, legs and the other arm
//     (MuJoCo collision with a margin), fixed by abducting the offending arm,
//   - balance: the whole-body CoM stays `com_margin` inside the support polygon of the soles, by
//     shifting the pelvis fore/aft; the cart-table ZMP (CoM acceleration) stays inside it too.
// Corrections are dilated and smoothed over time so they never add jerks. A motion that still
// fails a check is regenerated smaller and slower (up to `max_attempts`).
//
// Deterministic: the same (seed, split, index, families) gives the same motion bit for bit.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <mujoco/mujoco.h>

#include "hdc/motion.h"
#include "hdc/robot.h"
#include "stance.h"

namespace hdc::sim {

// train and val draw from the same families (all but the held-out ones) with disjoint seed
// streams and disjoint tempo bands; holdout uses only the held-out families.
enum class MotionSplit { Train, Val, Holdout };

MotionSplit parse_motion_split(const std::string& name);  // throws hdc::Error(InvalidArgument)
const char* motion_split_name(MotionSplit s) noexcept;

// All family names, those reserved for the holdout split, and those no split draws unless asked
// (`families`): added after the sets were fixed, so every default set stays as it was.
const std::vector<std::string>& motion_families();
const std::vector<std::string>& holdout_families();
const std::vector<std::string>& opt_in_families();
// The families a split draws from by default.
std::vector<std::string> split_families(MotionSplit split);

struct MotionGenOptions {
  double fps = 30.0;
  double min_seconds = 5.0, max_seconds = 60.0;
  double com_margin = 0.02;        // CoM at least this far inside the support polygon [m]
  double zmp_margin = 0.0;         // cart-table ZMP at least this far inside [m]
  double clearance = 0.03;         // arm geoms at least this far from other body parts [m]
  double velocity_fraction = 0.8;  // |q̇| ≤ this × the spec's velocity limit
  double limit_margin = 0.02;      // upper-body joints kept this far inside their limits [rad]
  // Pelvis shifted this far forward while moving (faded in and out with the motion): the H1's
  // home CoM sits only ~3 cm ahead of the heels, this moves it towards the middle of the feet.
  double forward_shift = 0.03;
  double max_foot_error = 0.001;   // foot position error the IK must reach [m]
  int max_attempts = 6;            // regenerate smaller/slower this many times before giving up
  void validate() const;           // throws hdc::Error(InvalidArgument)
};

struct MotionSegment {
  std::string family;
  double start = 0, end = 0;  // [s], before cross-fading
  std::vector<std::pair<std::string, double>> params;
};

// What the checks measured on the final motion.
struct MotionQuality {
  double max_foot_error_m = 0;     // worst foot-origin drift from home
  double max_foot_rot_rad = 0;     // worst foot orientation drift
  double min_com_margin_m = 0;     // smallest distance of the CoM inside the polygon
  double min_zmp_margin_m = 0;     // same for the cart-table ZMP
  double min_clearance_m = 0;      // smallest arm distance to other parts (capped at clearance)
  double max_velocity_ratio = 0;   // max |q̇| / limit
  double max_joint_limit_violation = 0;  // [rad], 0 when inside
  int attempts = 0;
  double amplitude_scale = 1, tempo_scale = 1;
  bool ok = false;
  std::string failure;             // the first failed check of the last attempt, if !ok
};

struct GeneratedMotion {
  std::string name;
  MotionSplit split = MotionSplit::Train;
  uint64_t seed = 0;
  double duration = 0;
  std::vector<MotionSegment> segments;
  MotionClip clip;  // fps frames; root pose + joints in spec order
  MotionQuality quality;
};

// One generator per thread: it owns a MuJoCo model copy (with clearance margins) and mjData.
class MotionGenerator {
 public:
  // The feet it plants are the spec's "feet" (left, right); throws hdc::Error(InvalidArgument)
  // naming that section when the spec has none, hdc::Error naming the scene for a missing body.
  MotionGenerator(const RobotSpec& spec, const std::string& scene_xml, MotionGenOptions options = {});
  ~MotionGenerator();
  MotionGenerator(const MotionGenerator&) = delete;
  MotionGenerator& operator=(const MotionGenerator&) = delete;

  // Motion `index` of a split. `families` empty = the split's families (else a subset the
  // caller chose). The result's quality.ok says whether every check passed.
  GeneratedMotion generate(uint64_t seed, MotionSplit split, int index,
                           const std::vector<std::string>& families = {});

  // Home pose on the model: pelvis pose, joints, foot poses, support polygon.
  const SupportPolygon& support_polygon() const noexcept { return polygon_; }
  const RobotSpec& spec() const noexcept { return spec_; }
  const MotionGenOptions& options() const noexcept { return opt_; }

  // Whole-body CoM (MuJoCo subtree of the root) of a pose; for tests and tools.
  Eigen::Vector3d center_of_mass(const Eigen::Vector3d& root_pos, const Eigen::Quaterniond& root_quat,
                                 const Eigen::VectorXd& q);
  // Smallest distance between an arm geom and another body part (other arm, torso, head, legs)
  // of a pose, capped at options().clearance; negative = penetration.
  double arm_clearance(const Eigen::Vector3d& root_pos, const Eigen::Quaterniond& root_quat, const Eigen::VectorXd& q);

 private:
  struct Impl;
  RobotSpec spec_;
  MotionGenOptions opt_;
  SupportPolygon polygon_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hdc::sim
