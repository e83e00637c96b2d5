// hdc-track — one reference motion tracked by a policy in MuJoCo; prints the PHC metrics,
// optionally writes them as JSON, the joint trajectories as CSV (robot vs reference, for plots)
// and renders a video with the reference as ghost markers.
//
//   hdc-track --policy FILE.safetensors|oracle|reference_pd --motion CSV
//             [--env clean|dr|dr_noise] [--obs-noise-level L] [--sampling stochastic|deterministic] [--seed S] [--max-seconds T] [--json F] [--trajectory F.csv] [--video F.mp4]
#include <csignal>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>

#include "hdc/error.h"
#include "tool_support.h"
#include "track.h"
#include "video.h"

using namespace hdc::sim;

static const char* kUsage =
    "usage: hdc-track --policy FILE.safetensors|oracle|reference_pd --motion CSV "
    "[--env clean|dr|dr_noise] [--obs-noise-level L] [--sampling stochastic|deterministic] [--seed S] [--max-seconds T] [--json F] [--trajectory F.csv] [--video F.mp4]";

int main(int argc, char** argv) {
  std::signal(SIGPIPE, SIG_IGN);  // a dying ffmpeg must give a write error, not kill us
  try {
    if (argc == 2 && std::string(argv[1]) == "--help") {
      std::puts(kUsage);
      return 0;
    }
    const Args args(argc, argv, {"policy", "motion", "env", "seed", "max-seconds", "json", "obs-noise-level", "trajectory", "video", "sampling"});
    const std::string policy_spec = args.get("policy");
    const std::string motion_path = args.get("motion");
    const Env env = parse_env(args.get_or("env", "clean"));
    const uint64_t seed = args.get_u64("seed", 0);

    ToolSetup setup = make_tool_setup(policy_spec, {motion_path}, sim_options_from_args(args));
    const auto& robot = setup.robot;
    const hdc::ReferenceMotion& ref = setup.motions.front();
    Sim& sim = *setup.sim;
    const auto& policy = setup.policy;
    const int max_frames = max_frames_arg(args, sim.control_dt());

    std::optional<VideoRecorder> video;
    if (args.has("video")) video.emplace(setup.sim_model->model(), args.get("video"));
    // One row per scored frame: time, the robot's q, the reference q (spec joint order).
    std::ofstream traj;
    if (args.has("trajectory")) {
      traj.open(args.get("trajectory"));
      if (!traj) throw hdc::Error(hdc::Status::IO, "cannot write trajectory file '" + args.get("trajectory") + "'");
      traj << "t";
      for (const auto& j : robot->spec().joints) traj << ",q_" << j.name;
      for (const auto& j : robot->spec().joints) traj << ",ref_" << j.name;
      traj << "\n";
    }
    FrameHook hook;
    if (video || traj.is_open()) {
      hook = [&](Sim& s, const hdc::MotionSample& r) {
        if (video) {
          char text[128];
          std::snprintf(text, sizeof text, "%s  t = %.2f s", motion_name(motion_path).c_str(), s.time());
          video->add_frame(s.model(), s.data(), r.body_pos, text);
        }
        if (traj.is_open()) {
          char cell[32];
          std::snprintf(cell, sizeof cell, "%.4f", r.time);
          traj << cell;
          for (int i = 0; i < s.state().q.size(); ++i) traj << ',' << s.state().q[i];
          for (int i = 0; i < r.q.size(); ++i) traj << ',' << r.q[i];
          traj << '\n';
        }
      };
    }
    const TrackResult result = track_motion(sim, *policy, ref, motion_name(motion_path), 0, hook, max_frames);
    if (video) video->close();
    if (traj.is_open() && !traj.flush())
      throw hdc::Error(hdc::Status::IO, "write error on trajectory file '" + args.get("trajectory") + "'");

    EvalReport report{policy->name(), env_name(env), seed, {result.metrics}, result.tick_seconds,
                      setup.options.obs_noise_level};
    report.sampling = args.get_or("sampling", "model");
    const MotionResult& m = result.metrics;
    std::printf("%s: %s after %d of %d frames (%.2f s)\n", m.name.c_str(), m.success ? "tracked" : "FAILED", m.frames,
                m.total_frames, (m.frames - 1) * sim.control_dt());
    std::fputs(report_table(report).c_str(), stdout);
    if (video) std::printf("video: %s (%d frames)\n", args.get("video").c_str(), video->frames());
    if (args.has("json")) write_json(args.get("json"), report_json(report));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hdc-track: %s\n", e.what());
    return 1;
  }
}
