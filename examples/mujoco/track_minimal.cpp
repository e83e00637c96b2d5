// track_minimal.cpp — the smallest use of the simulation library (hdc::sim): load a robot, a
// weights file and a motion, track the motion in MuJoCo with the HDC controller and print the
// result. tools/hdc-track is the full tool (policies, settings, JSON, video); this is the code a
// user copies into their own program.
//
//   hdc-track-minimal WEIGHTS.safetensors MOTION.csv [ROBOT_SPEC.json]
#include <cstdio>
#include <exception>
#include <memory>
#include <string>

#include "controller_policy.h"
#include "hdc/kinematics.h"
#include "hdc/motion.h"
#include "sim.h"
#include "track.h"

int main(int argc, char** argv) {
  if (argc < 3 || argc > 4) {
    std::fprintf(stderr, "usage: hdc-track-minimal WEIGHTS.safetensors MOTION.csv [ROBOT_SPEC.json]\n");
    return 2;
  }
  try {
    using namespace hdc::sim;
    // The immutable parts: the robot (spec + URDF kinematics) and the MuJoCo scene built from it.
    const std::string spec = argc == 4 ? argv[3] : default_spec_path();
    auto robot = hdc::RobotModel::load(spec);
    auto scene = std::make_shared<const SimModel>(default_scene_path(), RobotConfig::from_spec(robot->spec()));
    // The reference at the control rate, and the model checked against the robot.
    const hdc::ReferenceMotion motion = hdc::ReferenceMotion::load_csv(argv[2], robot);
    ControllerPolicy policy(argv[1], robot, motion);
    // One robot in the nominal simulator (SimOptions::for_env(Env::Dr, seed) randomizes it).
    Sim sim(scene, SimOptions::for_env(Env::Clean, 0));
    const TrackResult r = track_motion(sim, policy, motion, argv[2]);
    const MotionResult& m = r.metrics;
    std::printf("%s: %s after %d of %d frames, E_mpjpe %.1f mm, E_g-mpjpe %.1f mm, tick p50 %.3f ms\n",
                policy.name().c_str(), m.success ? "tracked" : "fell", m.frames, m.total_frames, m.sums.mpjpe_mm(),
                m.sums.mpjpe_g_mm(), 1e3 * median(r.tick_seconds));
    return m.success ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hdc-track-minimal: %s\n", e.what());
    return 1;
  }
}
