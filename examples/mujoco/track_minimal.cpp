// track_minimal.cpp — the smallest use of the simulation library (hdc::sim): load a robot, a
// weights file and a motion, track the motion in MuJoCo with the HDC controller and print the
// result. tools/hdc-track is the full tool (policies, settings, JSON, video); this is the code a
// user copies into their own program.
//
//   hdc-track-minimal WEIGHTS.safetensors MOTION.csv [ROBOT_SPEC.json]
#include <cstdio>
#include <memory>
#include <string>

#include "cli.h"
#include "controller_policy.h"
#include "hdc/kinematics.h"
#include "hdc/motion.h"
#include "sim.h"
#include "track.h"

int main(int argc, char** argv) {
  // The command line by the tools' convention (tools/cli/cli.h): -h, --version, exit status 2 for a usage error.
  hdc::cli::Args args("hdc-track-minimal", "Tracks MOTION.csv with the model WEIGHTS in MuJoCo and prints the result.",
                      {{"weights", "WEIGHTS.safetensors", "the trained model", "", true, true},
                       {"motion", "MOTION.csv", "the reference motion (LAFAN1 H1 CSV, 30 fps)", "", true, true},
                       {"spec", "ROBOT_SPEC.json", "robot spec", "the shipped robots/h1/h1.json", false, true}},
                      "exit status: 0 tracked, 1 the run failed (a missing or bad file), 2 a usage error, 3 the robot fell");
  return hdc::cli::run_main(args, argc, argv, [] {}, [&] {
    using namespace hdc::sim;
    // The immutable parts: the robot (spec + URDF kinematics) and the MuJoCo scene built from it.
    const std::string spec = args.has("spec") ? args.get("spec") : default_spec_path();
    auto robot = hdc::RobotModel::load(spec);
    auto scene = std::make_shared<const SimModel>(default_scene_path(), RobotConfig::from_spec(robot->spec()));
    // The reference at the control rate, and the model checked against the robot.
    const std::string motion_path = args.get("motion");
    const hdc::ReferenceMotion motion = hdc::ReferenceMotion::load_csv(motion_path, robot);
    ControllerPolicy policy(args.get("weights"), robot, motion);
    // One robot in the nominal simulator (SimOptions::for_env(Env::Dr, seed) randomizes it).
    Sim sim(scene, SimOptions::for_env(Env::Clean, 0));
    const TrackResult r = track_motion(sim, policy, motion, motion_path);
    const MotionResult& m = r.metrics;
    std::printf("%s: %s after %d of %d frames, E_mpjpe %.1f mm, E_g-mpjpe %.1f mm, tick p50 %.3f ms\n",
                policy.name().c_str(), m.success ? "tracked" : "fell", m.frames, m.total_frames, m.sums.mpjpe_mm(),
                m.sums.mpjpe_g_mm(), 1e3 * median(r.tick_seconds));
    return m.success ? hdc::cli::kExitOk : hdc::cli::kExitNotTracked;
  });
}
