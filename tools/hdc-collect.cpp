// hdc-collect — oracle rollouts in MuJoCo → an offline dataset (hdc-dataset-v1, docs/data.md).
//
//   hdc-collect --motions DIR --out DIR --stage pretrain|posttrain [--seed S] [--jobs J]
//               [--episodes-per-shard K] [--repeats R] [--max-episodes N] [--max-seconds T]
//               [--action-noise RAD] [--action-noise-tau S] [--obs-noise-level L] [--no-dr] [--no-pushes] [--push-max-vel V]
//               [--dr-range NAME=LO:HI,...] [--executor WEIGHTS.safetensors [--executor-mix B]]
//               [--drop-fallen] [--fall-trim-s S] [--robot SPEC.json] [--scene MJCF.xml] [--overwrite]
//
// DIR holds motion CSVs (all *.csv, sorted by name; in a folder with hdc-motions' manifest.json
// exactly the files it lists). Rerunning with the same settings resumes: finished shards are
// kept, the rest is collected. An --out folder with other settings, or with files a collection
// does not write, is refused; --overwrite replaces a dataset (removing only manifest.json and
// shard-*), it never removes a foreign file.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "collect.h"
#include "hdc/error.h"
#include "tool_support.h"

namespace fs = std::filesystem;

namespace {

const char* kHelp =
    "usage: hdc-collect --motions DIR --out DIR --stage pretrain|posttrain [--seed S] [--jobs J]\n"
    "                   [--episodes-per-shard K] [--repeats R] [--max-episodes N] [--max-seconds T]\n"
    "                   [--action-noise RAD] [--action-noise-tau S] [--obs-noise-level L] [--no-dr] [--no-pushes] [--push-max-vel 0.3]\n"
    "                   [--dr-range NAME=LO:HI,...]  (friction, mass, gain, latency_ms, com_offset=0:HI)\n"
    "                   [--executor WEIGHTS.safetensors [--executor-mix B]]  (the learned policy acts, the oracle labels)\n"
    "                   [--drop-fallen] [--fall-trim-s S] [--robot SPEC.json] [--scene MJCF.xml]\n"
    "                   [--overwrite]  (replace the dataset in --out instead of resuming it; removes only\n"
    "                                   manifest.json and shard-*, a folder with other files is refused)\n";

void bar(const hdc::sim::CollectProgress& p) {
  const double frac = p.episodes_total > 0 ? static_cast<double>(p.episodes_done) / p.episodes_total : 1.0;
  const int width = 30, fill = static_cast<int>(frac * width);
  const double fps = p.elapsed_s > 0 ? p.frames / p.elapsed_s : 0.0;
  std::fprintf(stderr, "\r[%.*s%*s] %ld/%ld episodes  %ld frames  %.0f frames/s  %.0f s", fill,
               "##############################", width - fill, "", p.episodes_done, p.episodes_total, p.frames, fps,
               p.elapsed_s);
  std::fflush(stderr);
}

// What the command line asks for.
struct CollectRun {
  std::string motions_dir, out_dir, stage;
  hdc::sim::CollectOptions opt;
};

CollectRun parse_run(const hdc::sim::Args& args) {
  CollectRun r;
  hdc::sim::CollectOptions& opt = r.opt;
  r.motions_dir = args.get("motions");
  r.out_dir = args.get("out");
  r.stage = args.get("stage");
  opt.seed = args.get_u64("seed", opt.seed);
  // Every number with its range, checked here (docs/reliability.md, "Value ranges"); a negative
  // --action-noise / --obs-noise-level means the stage default, --max-seconds 0 the whole motion.
  opt.jobs = args.get_int("jobs", opt.jobs, 1, 256);
  opt.episodes_per_shard = args.get_int("episodes-per-shard", opt.episodes_per_shard, 1, 1000000);
  opt.repeats = args.get_int("repeats", opt.repeats, 1, 10000);
  opt.max_episodes = args.get_int("max-episodes", opt.max_episodes, 0, 100000000);
  opt.max_seconds = args.get_double_in("max-seconds", opt.max_seconds, 0, hdc::sim::kMaxMaxSeconds);
  if (opt.max_seconds > 0 && opt.max_seconds < hdc::sim::kMinMaxSeconds)
    throw hdc::Error(hdc::Status::InvalidArgument, "--max-seconds needs 0 (the whole motion) or a number in [0.1, 86400], got '" +
                                                       args.get("max-seconds") + "'");
  opt.action_noise_max = args.get_double_in("action-noise", opt.action_noise_max, -1, 0.5);
  opt.action_noise_tau = args.get_double_in("action-noise-tau", opt.action_noise_tau, 0, 60);
  opt.obs_noise_level = args.get_double_in("obs-noise-level", opt.obs_noise_level, -1, 10);
  opt.push_max_vel = args.get_double_in("push-max-vel", opt.push_max_vel, 0, 5);
  opt.fall_trim_s = args.get_double_in("fall-trim-s", opt.fall_trim_s, 0, 60);
  opt.spec_path = args.get_or("robot", opt.spec_path);
  opt.scene_path = args.get_or("scene", opt.scene_path);
  opt.dr_range = args.get_or("dr-range", opt.dr_range);
  if (!opt.dr_range.empty()) (void)hdc::sim::DrRanges::data().with_ranges(opt.dr_range);  // each term's range, at parse time
  opt.executor = args.get_or("executor", opt.executor);
  opt.executor_mix = args.get_double_in("executor-mix", opt.executor_mix, 0, 1);  // 0 is refused by validate()
  if (args.has("no-dr")) opt.domain_randomization = false;
  if (args.has("no-pushes")) opt.pushes = false;
  if (args.has("drop-fallen")) opt.drop_fallen = true;
  if (args.has("overwrite")) opt.overwrite = true;
  return r;
}

// The collection with a progress bar, then its one-line summary.
void run(CollectRun r) {
  r.opt.stage = hdc::sim::parse_collect_stage(r.stage);
  // The tools' one listing: by the folder's manifest when it has one, a non-regular *.csv an error.
  const std::vector<hdc::sim::MotionFile> listed = hdc::sim::list_motion_files(r.motions_dir);
  const std::vector<std::string> files = hdc::sim::motion_paths(listed);
  for (const auto& f : listed) r.opt.motion_fps.push_back(f.fps);  // each motion at its manifest's rate
  const auto res = hdc::sim::collect_dataset(files, r.out_dir, r.opt, bar);
  std::fprintf(stderr, "\n");
  long resumed = 0;
  for (const auto& s : res.shards) resumed += s.resumed ? 1 : 0;
  std::printf("hdc-collect: %s: %ld frames, %ld episodes (%ld fell, %ld dropped) in %zu shards (%ld resumed); "
              "%ld frames this run in %.1f s = %.0f frames/s with %d jobs -> %s\n",
              r.stage.c_str(), res.frames, res.episodes, res.fallen, res.dropped, res.shards.size(), resumed,
              res.frames_this_run, res.wall_s, res.frames_per_s, r.opt.jobs, r.out_dir.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  CollectRun r;
  try {
    const hdc::sim::Args args(argc, argv,
                              {"motions", "out", "stage", "seed", "jobs", "episodes-per-shard", "repeats", "max-episodes",
                               "max-seconds", "action-noise", "action-noise-tau", "obs-noise-level", "push-max-vel", "fall-trim-s", "robot", "dr-range",
                               "executor", "executor-mix",
                               "scene"},
                              {"no-dr", "no-pushes", "drop-fallen", "overwrite"});
    r = parse_run(args);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hdc-collect: %s (see --help)\n", e.what());
    return 2;
  }
  try {
    run(std::move(r));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "\nhdc-collect: %s\n", e.what());
    return 1;
  }
  return 0;
}
