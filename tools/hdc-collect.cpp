// hdc-collect — oracle rollouts in MuJoCo → an offline dataset (hdc-dataset-v1, docs/data.md).
//
//   hdc-collect --motions DIR --out DIR --stage pretrain|posttrain [--seed S] [--jobs J]
//               [--episodes-per-shard K] [--repeats R] [--max-episodes N] [--max-seconds T]
//               [--action-noise RAD] [--action-noise-tau S] [--obs-noise-level L] [--no-dr] [--no-pushes] [--push-max-vel V]
//               [--dr-range NAME=LO:HI,...] [--executor WEIGHTS.safetensors [--executor-mix B]]
//               [--drop-fallen] [--fall-trim-s S] [--robot SPEC.json] [--scene MJCF.xml]
//
// DIR holds motion CSVs (all *.csv, sorted by name). Rerunning with the same settings resumes:
// finished shards are kept, the rest is collected.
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
    "                   [--drop-fallen] [--fall-trim-s S] [--robot SPEC.json] [--scene MJCF.xml]\n";

void bar(const hdc::sim::CollectProgress& p) {
  const double frac = p.episodes_total > 0 ? static_cast<double>(p.episodes_done) / p.episodes_total : 1.0;
  const int width = 30, fill = static_cast<int>(frac * width);
  const double fps = p.elapsed_s > 0 ? p.frames / p.elapsed_s : 0.0;
  std::fprintf(stderr, "\r[%.*s%*s] %ld/%ld episodes  %ld frames  %.0f frames/s  %.0f s", fill,
               "##############################", width - fill, "", p.episodes_done, p.episodes_total, p.frames, fps,
               p.elapsed_s);
  std::fflush(stderr);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  std::string motions_dir, out_dir, stage;
  hdc::sim::CollectOptions opt;
  try {
    const hdc::sim::Args args(argc, argv,
                              {"motions", "out", "stage", "seed", "jobs", "episodes-per-shard", "repeats", "max-episodes",
                               "max-seconds", "action-noise", "action-noise-tau", "obs-noise-level", "push-max-vel", "fall-trim-s", "robot", "dr-range",
                               "executor", "executor-mix",
                               "scene"},
                              {"no-dr", "no-pushes", "drop-fallen"});
    motions_dir = args.get("motions");
    out_dir = args.get("out");
    stage = args.get("stage");
    opt.seed = args.get_u64("seed", opt.seed);
    opt.jobs = static_cast<int>(args.get_long("jobs", opt.jobs, 1, 256));
    opt.episodes_per_shard = static_cast<int>(args.get_long("episodes-per-shard", opt.episodes_per_shard, 1, 1000000));
    opt.repeats = static_cast<int>(args.get_long("repeats", opt.repeats, 1, 10000));
    opt.max_episodes = static_cast<int>(args.get_long("max-episodes", opt.max_episodes, 0, 100000000));
    opt.max_seconds = args.get_double_or("max-seconds", opt.max_seconds);
    opt.action_noise_max = args.get_double_or("action-noise", opt.action_noise_max);
    opt.action_noise_tau = args.get_double_or("action-noise-tau", opt.action_noise_tau);
    opt.obs_noise_level = args.get_double_or("obs-noise-level", opt.obs_noise_level);
    opt.push_max_vel = args.get_double_or("push-max-vel", opt.push_max_vel);
    opt.fall_trim_s = args.get_double_or("fall-trim-s", opt.fall_trim_s);
    opt.spec_path = args.get_or("robot", opt.spec_path);
    opt.scene_path = args.get_or("scene", opt.scene_path);
    opt.dr_range = args.get_or("dr-range", opt.dr_range);
    opt.executor = args.get_or("executor", opt.executor);
    opt.executor_mix = args.get_double_or("executor-mix", opt.executor_mix);
    if (args.has("no-dr")) opt.domain_randomization = false;
    if (args.has("no-pushes")) opt.pushes = false;
    if (args.has("drop-fallen")) opt.drop_fallen = true;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hdc-collect: %s (see --help)\n", e.what());
    return 2;
  }
  try {
    opt.stage = hdc::sim::parse_collect_stage(stage);
    if (!fs::is_directory(motions_dir)) throw hdc::Error(hdc::Status::IO, "no motion directory " + motions_dir);
    std::vector<std::string> files;
    for (const auto& e : fs::directory_iterator(motions_dir))
      if (e.is_regular_file() && e.path().extension() == ".csv") files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
    if (files.empty()) throw hdc::Error(hdc::Status::IO, "no .csv motions in " + motions_dir);
    const auto r = hdc::sim::collect_dataset(files, out_dir, opt, bar);
    std::fprintf(stderr, "\n");
    long resumed = 0;
    for (const auto& s : r.shards) resumed += s.resumed ? 1 : 0;
    std::printf("hdc-collect: %s: %ld frames, %ld episodes (%ld fell, %ld dropped) in %zu shards (%ld resumed); "
                "%ld frames this run in %.1f s = %.0f frames/s with %d jobs -> %s\n",
                stage.c_str(), r.frames, r.episodes, r.fallen, r.dropped, r.shards.size(), resumed, r.frames_this_run,
                r.wall_s, r.frames_per_s, opt.jobs, out_dir.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "\nhdc-collect: %s\n", e.what());
    return 1;
  }
  return 0;
}
