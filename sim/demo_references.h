// demo_references.h — three short analytic reference motions for exercising the oracle before
// (and independently of) motion files: arm waves, knee bends with an arm overhead, and boxing
// with a torso twist. Each is home pose + smooth joint trajectories; the pelvis pose keeps the
// soles where they are at home (knee bends lower the pelvis by the leg geometry).
#pragma once

#include <string>

#include "hdc/motion.h"

namespace hdc::sim {

enum class DemoMotion { ArmWaves, KneeBends, BoxingTwist };

const char* demo_motion_name(DemoMotion m) noexcept;
// Fills the pose, velocities and joint trajectory of `ref` (q, qd resized to 19; body_pos and
// body_vel are left alone) with the reference at time t [s]. No allocation once sized.
void demo_reference(DemoMotion m, double t, MotionSample& ref);

// The same motion as a clip in the motion-file schema (for ReferenceMotion / track_motion).
MotionClip demo_clip(DemoMotion m, double seconds, double fps = 30.0);

}  // namespace hdc::sim
