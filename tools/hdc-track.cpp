// hdc-track — one reference motion tracked by a policy in MuJoCo; prints the PHC metrics,
// optionally writes them as JSON, the joint trajectories as CSV (robot vs reference, for plots)
// and renders a video with the reference as ghost markers, or shows the run live in a window
// (--viewer). `hdc-track --help` lists the options; exit status 3 when the motion is not tracked
// (docs/tools.md).
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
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
#ifdef HDC_HAVE_VIEWER
#include "viewer.h"
#endif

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
  std::optional<std::string> json_path, trajectory_path, video_path, screenshot_path;
  std::string sampling;
  bool viewer = false;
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
  r.viewer = args.has("viewer");
  if (args.has("screenshot")) r.screenshot_path = args.get("screenshot");
  if (r.screenshot_path && !r.viewer) throw hdc::Error(hdc::Status::InvalidArgument, "--screenshot needs --viewer");
  // MuJoCo resolves its OpenGL functions once per process: from OSMesa (video) or the window's GL.
  if (r.viewer && r.video_path) throw hdc::Error(hdc::Status::InvalidArgument, "--viewer and --video cannot be combined");
#ifndef HDC_HAVE_VIEWER
  if (r.viewer) throw hdc::Error(hdc::Status::State, "--viewer: this hdc-track was built without GLFW (libglfw3-dev)");
#endif
  const auto set = [](const char* var) { return std::getenv(var) && *std::getenv(var); };
  if (r.viewer && !set("DISPLAY") && !set("WAYLAND_DISPLAY"))  // before loading anything
    throw hdc::Error(hdc::Status::IO, "--viewer needs a display (DISPLAY is not set); use --video F.mp4 to render offscreen");
  // Every output checked before any simulation, not found unwritable after it.
  if (r.json_path) check_output_file(*r.json_path, "--json");
  if (r.trajectory_path) check_output_file(*r.trajectory_path, "--trajectory");
  if (r.video_path) check_output_file(*r.video_path, "--video");
  if (r.screenshot_path) check_output_file(*r.screenshot_path, "--screenshot");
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

// The run's line ("tracked" / "FAILED after …"), the metrics table, and the JSON when asked.
void report(const TrackRun& r, const ToolSetup& setup, const std::string& policy_name, const TrackResult& result) {
  EvalReport report{policy_name, env_name(r.env), r.seed, {result.metrics}, result.tick_seconds,
                    setup.options.obs_noise_level};
  report.sampling = r.sampling;
  const MotionResult& m = result.metrics;
  std::printf("%s: %s after %d of %d frames (%.2f s)\n", m.name.c_str(), m.success ? "tracked" : "FAILED", m.frames,
              m.total_frames, (m.frames - 1) * setup.sim->control_dt());
  std::fputs(report_table(report).c_str(), stdout);
  std::fflush(stdout);
  if (r.json_path) write_json(*r.json_path, report_json(report));
}

#ifdef HDC_HAVE_VIEWER
// The policy with the wall time of its last act() kept, for the viewer's overlay.
class TimedPolicy final : public SimPolicy {
 public:
  explicit TimedPolicy(SimPolicy& inner) : inner_(inner) {}
  std::string name() const override { return inner_.name(); }
  void bind(Sim& sim, const hdc::ReferenceMotion& ref) override {
    SimPolicy::bind(sim, ref);
    inner_.bind(sim, ref);
  }
  hdc::Status reset(const hdc::RobotState& state) override { return inner_.reset(state); }
  hdc::Status act(const hdc::RobotState& state, double t, Eigen::Ref<Eigen::VectorXd> targets) override {
    const auto t0 = std::chrono::steady_clock::now();
    const hdc::Status st = inner_.act(state, t, targets);
    last_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return st;
  }
  double last_seconds() const noexcept { return last_seconds_; }

 private:
  SimPolicy& inner_;
  double last_seconds_ = 0;
};

// The run shown live: each scored frame drawn and paced to the wall clock, the metrics printed,
// then the window held until the user quits (or, with --screenshot, the last frame written).
// Closing the window early ends the run without metrics (exit 0).
int run_viewer(const TrackRun& r, ToolSetup& setup, int max_frames) {
  const hdc::ReferenceMotion& ref = setup.motions.front();
  Sim& sim = *setup.sim;
  const std::string name = motion_name(r.motion_path);
  ViewerOptions vo;
  vo.tick_seconds = sim.control_dt();
  Viewer viewer(setup.sim_model->model(), vo);
  TimedPolicy policy(*setup.policy);
  ViewerStatus status;
  status.name = name;
  const int frames = max_frames > 0 ? std::min(max_frames, ref.num_frames()) : ref.num_frames();
  status.duration = (frames - 1) * sim.control_dt();
  std::optional<VideoRecorder> no_video;
  std::ofstream traj;
  if (r.trajectory_path) open_trajectory(traj, *r.trajectory_path, setup.robot->spec());
  const FrameHook rows = frame_hook(no_video, traj, name);
  const MetricThresholds th;  // the scorer's failure rule, for "success so far"
  const FrameHook hook = [&](Sim& s, const hdc::MotionSample& f) {
    if (rows) rows(s, f);
    const Eigen::Matrix3Xd& p = s.body_positions();
    status.time = s.time();
    status.error_m = (p - f.body_pos).colwise().norm().mean();
    if (status.error_m > th.max_mean_distance || p(2, th.root_index) < th.min_pelvis_height) status.tracking = false;
    status.tick_ms = 1000.0 * policy.last_seconds();
    viewer.frame(s.model(), s.data(), f.body_pos, status);
  };
  TrackResult result;
  try {
    result = track_motion(sim, policy, ref, name, 0, hook, max_frames);
  } catch (const ViewerClosed& c) {
    std::printf("%s: viewer closed at t = %.2f s (no metrics)\n", name.c_str(), c.time);
    return hdc::cli::kExitOk;
  }
  if (traj.is_open() && !traj.flush())
    throw hdc::Error(hdc::Status::IO, "write error on trajectory file '" + *r.trajectory_path + "'");
  const MotionResult& m = result.metrics;
  report(r, setup, policy.name(), result);
  status.result = m.success ? "tracked" : "FAILED";
  if (r.screenshot_path) {
    viewer.write_screenshot(status, *r.screenshot_path);
    std::printf("screenshot: %s\n", r.screenshot_path->c_str());
  } else {
    viewer.hold(status);
  }
  return m.success ? hdc::cli::kExitOk : hdc::cli::kExitNotTracked;
}
#endif

// The motion tracked, the video and trajectory written, the metrics printed (and as JSON);
// kExitNotTracked when the robot fell or lost the motion.
int run(const TrackRun& r) {
  ToolSetup setup = make_tool_setup(r.policy_spec, {{r.motion_path, r.fps}}, r.sim_options);
  const hdc::ReferenceMotion& ref = setup.motions.front();
  Sim& sim = *setup.sim;
  const auto& policy = setup.policy;
  const int max_frames = max_frames_for(r.max_seconds, sim.control_dt());
#ifdef HDC_HAVE_VIEWER
  if (r.viewer) return run_viewer(r, setup, max_frames);
#endif

  std::optional<VideoRecorder> video;
  if (r.video_path) video.emplace(setup.sim_model->model(), *r.video_path);
  std::ofstream traj;
  if (r.trajectory_path) open_trajectory(traj, *r.trajectory_path, setup.robot->spec());
  const FrameHook hook = frame_hook(video, traj, motion_name(r.motion_path));
  const TrackResult result = track_motion(sim, *policy, ref, motion_name(r.motion_path), 0, hook, max_frames);
  if (video) video->close();
  if (traj.is_open() && !traj.flush())
    throw hdc::Error(hdc::Status::IO, "write error on trajectory file '" + *r.trajectory_path + "'");

  const MotionResult& m = result.metrics;
  report(r, setup, policy->name(), result);
  if (video) std::printf("video: %s (%d frames)\n", r.video_path->c_str(), video->frames());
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
  o.push_back({"viewer", "", "show the run live in a window, in real time (keys: space pause, right arrow step, "
                             "S slow motion, Esc quit; not with --video)"});
  o.push_back({"screenshot", "F.ppm", "with --viewer: write the last frame to F.ppm and close the window at the end"});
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
