// hdc-collect — oracle rollouts in MuJoCo → an offline dataset (hdc-dataset-v1, docs/data.md).
//
//   hdc-collect --motions DIR --out DIR --stage pretrain|posttrain [--seed S] [--jobs J]
//               [--episodes-per-shard K] [--repeats R] [--max-episodes N] [--max-seconds T]
//               [--action-noise RAD] [--obs-noise-level L] [--no-dr] [--no-pushes] [--push-max-vel V]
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

namespace fs = std::filesystem;

namespace {

[[noreturn]] void usage_error(const std::string& msg) {
  std::fprintf(stderr, "hdc-collect: %s (see --help)\n", msg.c_str());
  std::exit(2);
}

const char* kHelp =
    "usage: hdc-collect --motions DIR --out DIR --stage pretrain|posttrain [--seed S] [--jobs J]\n"
    "                   [--episodes-per-shard K] [--repeats R] [--max-episodes N] [--max-seconds T]\n"
    "                   [--action-noise RAD] [--obs-noise-level L] [--no-dr] [--no-pushes] [--push-max-vel 0.3]\n"
    "                   [--drop-fallen] [--fall-trim-s S] [--robot SPEC.json] [--scene MJCF.xml]\n";

long parse_long(const std::string& flag, const std::string& v, long lo, long hi) {
  try {
    std::size_t pos = 0;
    const long x = std::stol(v, &pos);
    if (pos != v.size() || x < lo || x > hi) throw std::out_of_range("range");
    return x;
  } catch (const std::exception&) {
    usage_error(flag + " expects an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" + v + "'");
  }
}

double parse_double(const std::string& flag, const std::string& v) {
  try {
    std::size_t pos = 0;
    const double x = std::stod(v, &pos);
    if (pos != v.size()) throw std::invalid_argument("trailing");
    return x;
  } catch (const std::exception&) {
    usage_error(flag + " expects a number, got '" + v + "'");
  }
}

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
  std::string motions_dir, out_dir, stage;
  hdc::sim::CollectOptions opt;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage_error(a + " needs a value");
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::fputs(kHelp, stdout);
      return 0;
    } else if (a == "--motions") motions_dir = value();
    else if (a == "--out") out_dir = value();
    else if (a == "--stage") stage = value();
    else if (a == "--seed") opt.seed = static_cast<uint64_t>(parse_long(a, value(), 0, 0x7fffffffffffffffL));
    else if (a == "--jobs") opt.jobs = static_cast<int>(parse_long(a, value(), 1, 256));
    else if (a == "--episodes-per-shard") opt.episodes_per_shard = static_cast<int>(parse_long(a, value(), 1, 1000000));
    else if (a == "--repeats") opt.repeats = static_cast<int>(parse_long(a, value(), 1, 10000));
    else if (a == "--max-episodes") opt.max_episodes = static_cast<int>(parse_long(a, value(), 0, 100000000));
    else if (a == "--max-seconds") opt.max_seconds = parse_double(a, value());
    else if (a == "--action-noise") opt.action_noise_max = parse_double(a, value());
    else if (a == "--obs-noise-level") opt.obs_noise_level = parse_double(a, value());
    else if (a == "--no-dr") opt.domain_randomization = false;
    else if (a == "--no-pushes") opt.pushes = false;
    else if (a == "--push-max-vel") opt.push_max_vel = parse_double(a, value());
    else if (a == "--drop-fallen") opt.drop_fallen = true;
    else if (a == "--fall-trim-s") opt.fall_trim_s = parse_double(a, value());
    else if (a == "--robot") opt.spec_path = value();
    else if (a == "--scene") opt.scene_path = value();
    else usage_error("unknown argument '" + a + "'");
  }
  if (motions_dir.empty()) usage_error("--motions DIR is required");
  if (out_dir.empty()) usage_error("--out DIR is required");
  if (stage.empty()) usage_error("--stage pretrain|posttrain is required");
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
