// hdc-track — one reference motion tracked by a policy in MuJoCo; prints the PHC metrics,
// optionally writes them as JSON, the joint trajectories as CSV (robot vs reference, for plots)
// and renders a video with the reference as ghost markers. `hdc-track --help` lists the
// options; exit status 3 when the motion is not tracked (docs/tools.md).
#include <csignal>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli.h"
#include "hdc/error.h"
#include "tool_support.h"
#include "track.h"
#include "video.h"

using namespace hdc::sim;

namespace {

// What the command line asks for.
struct TrackRun {
  std::string policy_spec, motion_path;
  double fps = kDefaultMotionFps;  // the CSV's frame rate
  Env env = Env::Clean;
  uint64_t seed = 0;
  SimOptions sim_options;
  std::optional<double> max_seconds;
  std::optional<std::string> json_path, trajectory_path, video_path;
  std::string sampling;
};

TrackRun parse_run(const Args& args) {
  TrackRun r;
  r.policy_spec = args.get("policy");
  r.motion_path = args.get("motion");
  r.fps = motion_fps_arg(args);
  r.env = parse_env(args.get_or("env", "clean"));
  r.seed = args.get_u64("seed", 0);
  r.sim_options = sim_options_from_args(args);
  r.max_seconds = max_seconds_arg(args);
  if (args.has("json")) r.json_path = args.get("json");
  if (args.has("trajectory")) r.trajectory_path = args.get("trajectory");
  if (args.has("video")) r.video_path = args.get("video");
  r.sampling = args.get_or("sampling", "model");
  // Every output checked before any simulation, not found unwritable after it.
  if (r.json_path) check_output_file(*r.json_path, "--json");
  if (r.trajectory_path) check_output_file(*r.trajectory_path, "--trajectory");
  if (r.video_path) check_output_file(*r.video_path, "--video");
  return r;
}

// The trajectory CSV with its header: t, the robot's q, the reference q (spec joint order).
void open_trajectory(std::ofstream& traj, const std::string& path, const hdc::RobotSpec& spec) {
  traj.open(path);
  if (!traj) throw hdc::Error(hdc::Status::IO, "cannot write trajectory file '" + path + "'");
  traj << "t";
  for (const auto& j : spec.joints) traj << ",q_" << j.name;
  for (const auto& j : spec.joints) traj << ",ref_" << j.name;
  traj << "\n";
}

// Per scored frame: a video frame with the reference as ghosts, a trajectory row.
FrameHook frame_hook(std::optional<VideoRecorder>& video, std::ofstream& traj, const std::string& name) {
  if (!video && !traj.is_open()) return {};
  return [&video, &traj, name](Sim& s, const hdc::MotionSample& r) {
    if (video) {
      char text[128];
      std::snprintf(text, sizeof text, "%s  t = %.2f s", name.c_str(), s.time());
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

// The motion tracked, the video and trajectory written, the metrics printed (and as JSON);
// kExitNotTracked when the robot fell or lost the motion.
int run(const TrackRun& r) {
  ToolSetup setup = make_tool_setup(r.policy_spec, {{r.motion_path, r.fps}}, r.sim_options);
  const hdc::ReferenceMotion& ref = setup.motions.front();
  Sim& sim = *setup.sim;
  const auto& policy = setup.policy;
  const int max_frames = max_frames_for(r.max_seconds, sim.control_dt());

  std::optional<VideoRecorder> video;
  if (r.video_path) video.emplace(setup.sim_model->model(), *r.video_path);
  std::ofstream traj;
  if (r.trajectory_path) open_trajectory(traj, *r.trajectory_path, setup.robot->spec());
  const FrameHook hook = frame_hook(video, traj, motion_name(r.motion_path));
  const TrackResult result = track_motion(sim, *policy, ref, motion_name(r.motion_path), 0, hook, max_frames);
  if (video) video->close();
  if (traj.is_open() && !traj.flush())
    throw hdc::Error(hdc::Status::IO, "write error on trajectory file '" + *r.trajectory_path + "'");

  EvalReport report{policy->name(), env_name(r.env), r.seed, {result.metrics}, result.tick_seconds,
                    setup.options.obs_noise_level};
  report.sampling = r.sampling;
  const MotionResult& m = result.metrics;
  std::printf("%s: %s after %d of %d frames (%.2f s)\n", m.name.c_str(), m.success ? "tracked" : "FAILED", m.frames,
              m.total_frames, (m.frames - 1) * sim.control_dt());
  std::fputs(report_table(report).c_str(), stdout);
  if (video) std::printf("video: %s (%d frames)\n", r.video_path->c_str(), video->frames());
  if (r.json_path) write_json(*r.json_path, report_json(report));
  return m.success ? hdc::cli::kExitOk : hdc::cli::kExitNotTracked;
}

std::vector<hdc::cli::Option> options() {
  std::vector<hdc::cli::Option> o = {shared_option("policy"),
                                     {"motion", "CSV", "the reference motion (LAFAN1 H1 CSV)", "", true},
                                     shared_option("fps")};
  for (const char* n : {"env", "obs-noise-level", "sampling", "oracle-reference", "seed", "max-seconds", "json"})
    o.push_back(shared_option(n));
  o.push_back({"trajectory", "F.csv", "also write t, the robot's q and the reference q per frame to F.csv"});
  o.push_back({"video", "F.mp4", "also render a video with the reference as ghost markers (ffmpeg)"});
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  std::signal(SIGPIPE, SIG_IGN);  // a dying ffmpeg must give a write error, not kill us
  hdc::cli::Args args("hdc-track", "Tracks one reference motion with a policy in MuJoCo and prints the metrics.", options(),
                      "exit status: 0 tracked, 1 the run failed (a missing or bad file, I/O, the simulation), "
                      "2 a usage error, 3 not tracked (the robot fell or lost the motion)");
  TrackRun r;
  return hdc::cli::run_main(args, argc, argv, [&] { r = parse_run(args); }, [&] { return run(r); });
}
