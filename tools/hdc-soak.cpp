// hdc-soak — a long run: a policy tracks reference motions in MuJoCo for M simulated minutes,
// to show there is no drift, no NaN/Inf and no memory growth, and that a seed fixes the
// trajectory. `hdc-soak --help` lists the options (docs/tools.md, docs/reliability.md).
//
// The motions (a folder's, name-sorted) are chained and looped: each runs from its first frame
// (track_motion, episode e of the seed); when the robot falls or loses the motion (design.md
// "Metrics": pelvis below 0.5 m or mean body error above 0.5 m) the same motion restarts from
// its start, and the fall is counted; with --skip-failed the next motion starts instead (so a
// motion the policy cannot track does not take over the run). It reports ticks, falls,
// non-finite values in the sim state, the policy's observations and its targets (all must be
// 0), tick latency p50/p99/max in the first vs the last minute (and p50 per minute), the mean
// tracking error per simulated minute, RSS (/proc/self/statm) at start, after the first 10 s
// and at the end, episodes per motion, and a trajectory hash: 64-bit FNV-1a over the bytes of
// every target the policy returned.
#include <unistd.h>

#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>

#include "cli.h"
#include "controller_policy.h"
#include "hdc/error.h"
#include "tool_support.h"
#include "track.h"

using namespace hdc::sim;

namespace {

using Clock = std::chrono::steady_clock;

// Resident set size in bytes (second field of /proc/self/statm, in pages); 0 if unreadable.
double rss_bytes() {
  std::ifstream f("/proc/self/statm");
  long size = 0, resident = 0;
  if (!(f >> size >> resident)) return 0.0;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE));
}

uint64_t fnv1a(uint64_t h, const void* data, size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

long count_nonfinite(const double* v, long n) {
  long bad = 0;
  for (long i = 0; i < n; ++i) bad += std::isfinite(v[i]) ? 0 : 1;
  return bad;
}

// Everything measured during the run; sized and written (so resident) before the first tick,
// so the loop itself does not grow the RSS: the figures are then the library's, not the tool's.
struct SoakStats {
  double time_offset = 0.0;          // simulated seconds of the finished episodes
  size_t n = 0;                      // policy ticks so far
  std::vector<double> tick_time;     // simulated time of each policy tick [s]
  std::vector<double> tick_seconds;  // its wall time
  std::vector<double> err_sum;       // per simulated minute: Σ mean body distance [m]
  std::vector<long> err_frames;
  long nonfinite_state = 0, nonfinite_obs = 0, nonfinite_actions = 0, policy_errors = 0;
  uint64_t hash = 14695981039346656037ull;
  double last_pelvis_z = 1.0;
};

// The policy under test, wrapped: times each tick and checks and hashes what goes in and out.
class Probe final : public SimPolicy {
 public:
  Probe(SimPolicy& inner, SoakStats& s) : inner_(inner), s_(s), ctl_(dynamic_cast<const ControllerPolicy*>(&inner)) {}
  std::string name() const override { return inner_.name(); }
  void bind(Sim& sim, const hdc::ReferenceMotion& ref) override {
    SimPolicy::bind(sim, ref);
    inner_.bind(sim, ref);
  }
  hdc::Status reset(const hdc::RobotState& state) override { return inner_.reset(state); }
  hdc::Status act(const hdc::RobotState& st, double t, Eigen::Ref<Eigen::VectorXd> targets) override {
    s_.nonfinite_state += count_nonfinite(st.q.data(), st.q.size()) + count_nonfinite(st.qd.data(), st.qd.size()) +
                          count_nonfinite(st.root_pos.data(), 3) + count_nonfinite(st.imu_gyro.data(), 3);
    const auto t0 = Clock::now();
    const hdc::Status status = inner_.act(st, t, targets);
    if (s_.n < s_.tick_time.size()) {
      s_.tick_seconds[s_.n] = std::chrono::duration<double>(Clock::now() - t0).count();
      s_.tick_time[s_.n++] = s_.time_offset + sim().time();
    }
    if (status != hdc::Status::Ok) ++s_.policy_errors;
    if (ctl_)
      for (float v : ctl_->last_observation()) s_.nonfinite_obs += std::isfinite(v) ? 0 : 1;
    s_.nonfinite_actions += count_nonfinite(targets.data(), targets.size());
    s_.hash = fnv1a(s_.hash, targets.data(), sizeof(double) * static_cast<size_t>(targets.size()));
    return status;
  }
  const ControllerPolicy* controller_policy() const noexcept { return ctl_; }

 private:
  SimPolicy& inner_;
  SoakStats& s_;
  const ControllerPolicy* ctl_;
};

struct Window {
  double p50 = 0, p99 = 0, max = 0;
  size_t n = 0;
};

// Latency [ms] of the ticks with simulated time in [t0, t1).
Window window(const SoakStats& s, double t0, double t1) {
  std::vector<double> ms;
  for (size_t i = 0; i < s.n; ++i)
    if (s.tick_time[i] >= t0 && s.tick_time[i] < t1) ms.push_back(1000.0 * s.tick_seconds[i]);
  Window w;
  w.n = ms.size();
  w.p50 = percentile(ms, 0.5);
  w.p99 = percentile(ms, 0.99);
  w.max = percentile(ms, 1.0);
  return w;
}

nlohmann::json window_json(const Window& w) {
  return {{"p50_ms", w.p50}, {"p99_ms", w.p99}, {"max_ms", w.max}, {"ticks", w.n}};
}

// What the command line asks for.
struct SoakRun {
  bool skip_failed = false;
  std::string policy_spec;
  double minutes = 10.0;
  Env env = Env::Clean;
  uint64_t seed = 0;
  std::vector<MotionFile> files;  // each with its frame rate
  SimOptions sim_options;
  std::string sampling;
  std::optional<std::string> json_path;
};

SoakRun parse_run(const Args& args) {
  SoakRun r;
  r.skip_failed = args.has("skip-failed");
  r.policy_spec = args.get("policy");
  if (args.has("motions") == args.has("motion")) throw hdc::Error(hdc::Status::InvalidArgument, "give one of --motions DIR or --motion CSV");
  // A few ticks (0.001 min = 60 ms) to one day of simulated time.
  r.minutes = args.get_double_in("minutes", 10.0, 0.001, 1440);
  r.env = parse_env(args.get_or("env", "clean"));
  r.seed = args.get_u64("seed", 0);
  if (args.has("motions") && args.has("fps"))
    throw hdc::Error(hdc::Status::InvalidArgument, "--fps applies to --motion CSV (a folder's frame rates come from its manifest)");
  r.sim_options = sim_options_from_args(args);
  r.sampling = args.get_or("sampling", "model");
  if (args.has("json")) r.json_path = args.get("json");
  // The values above (a usage error), then the files (a failed run).
  r.files = args.has("motions") ? list_motion_files(args.get("motions"))
                                 : std::vector<MotionFile>{{args.get("motion"), motion_fps_arg(args)}};
  if (r.json_path) check_output_file(*r.json_path, "--json");  // before the run, not after it
  return r;
}

// The run's length: policy ticks, simulated seconds and minutes (the last one maybe partial).
struct SoakLength {
  long total_ticks = 0;
  double duration = 0;
  int n_minutes = 0;
};

// What the chained episodes came to.
struct SoakTally {
  long ticks = 0, episodes = 0, completed = 0, falls = 0, lost = 0;
  std::vector<long> runs;  // episodes started per motion
  double warmup_s = 0, rss_setup = 0, rss_warm = 0, rss_max = 0, rss_end = 0, wall = 0;
};

// The motions chained and looped until total_ticks: a failed motion restarts from its start
// unless skip_failed; RSS after setup, after the warm-up and at its largest.
SoakTally run_episodes(const SoakRun& r, const ToolSetup& setup, Probe& probe, SoakStats& s, const FrameHook& hook,
                       const SoakLength& len) {
  const std::vector<hdc::ReferenceMotion>& motions = setup.motions;
  Sim& sim = *setup.sim;
  const double dt = sim.control_dt();
  SoakTally t;
  t.warmup_s = std::min(10.0, len.duration / 2);
  t.rss_setup = rss_bytes();
  t.runs.assign(motions.size(), 0);
  size_t mi = 0;
  const auto wall0 = Clock::now();
  while (t.ticks < len.total_ticks) {
    const hdc::ReferenceMotion& ref = motions[mi];
    const long left = len.total_ticks - t.ticks;
    const int max_frames = left + 1 < ref.num_frames() ? static_cast<int>(left + 1) : 0;
    const TrackResult res = track_motion(sim, probe, ref, motion_name(r.files[mi].path), static_cast<uint64_t>(t.episodes), hook, max_frames);
    ++t.episodes;
    ++t.runs[mi];
    const long n = static_cast<long>(res.tick_seconds.size());
    if (n == 0) throw hdc::Error(hdc::Status::State, "policy '" + setup.policy->name() + "' failed at the first frame of '" + r.files[mi].path + "'");
    t.ticks += n;
    s.time_offset += static_cast<double>(n) * dt;
    if (res.metrics.success && max_frames == 0) ++t.completed;
    if (!res.metrics.success) {
      if (s.last_pelvis_z < MetricThresholds{}.min_pelvis_height)
        ++t.falls;
      else
        ++t.lost;
    }
    // chained; a failed motion restarts from its start unless --skip-failed
    if (res.metrics.success || r.skip_failed) mi = (mi + 1) % motions.size();
    if (t.rss_warm == 0.0 && s.time_offset >= t.warmup_s) t.rss_warm = rss_bytes();
    t.rss_max = std::max(t.rss_max, rss_bytes());
  }
  t.wall = std::chrono::duration<double>(Clock::now() - wall0).count();
  t.rss_end = rss_bytes();
  return t;
}

// The report (the JSON of --json; the printed summary is read from it).
nlohmann::json soak_json(const SoakRun& r, const ToolSetup& setup, const Probe& probe, const SoakStats& s,
                         const SoakLength& len, const SoakTally& t, double rss_start, const std::string& hash) {
  const double win = std::min(60.0, len.duration / 2);
  const Window first = window(s, 0.0, win), last = window(s, len.duration - win, len.duration + 1.0);
  nlohmann::json j;
  j["policy"] = setup.policy->name();
  j["env"] = env_name(r.env);
  j["obs_noise_level"] = setup.options.obs_noise_level;
  j["sampling"] = r.sampling;
  j["seed"] = r.seed;
  j["motions"] = r.files.size();
  j["skip_failed"] = r.skip_failed;
  nlohmann::json per = nlohmann::json::object();
  for (size_t i = 0; i < r.files.size(); ++i) per[motion_name(r.files[i].path)] = t.runs[i];
  j["episodes_per_motion"] = per;
  j["sim_seconds"] = len.duration;
  j["wall_seconds"] = t.wall;
  j["ticks"] = t.ticks;
  j["episodes"] = t.episodes;
  j["motions_completed"] = t.completed;
  j["falls"] = t.falls;
  j["lost"] = t.lost;
  j["nonfinite"] = {{"state", s.nonfinite_state}, {"obs", probe.controller_policy() ? nlohmann::json(s.nonfinite_obs) : nlohmann::json(nullptr)},
                    {"actions", s.nonfinite_actions}};
  j["policy_errors"] = s.policy_errors;
  if (const ControllerPolicy* cp = probe.controller_policy()) {
    const hdc::ControllerFaults& f = cp->controller().faults();
    j["controller_faults"] = {{"nonfinite_obs", f.nonfinite_obs}, {"not_primed", f.not_primed},
                              {"nonfinite_actions", f.nonfinite_actions}, {"clipped_obs", f.clipped_obs},
                              {"clipped_actions", f.clipped_actions}};
  }
  nlohmann::json p50_per_minute = nlohmann::json::array();  // a trend here is drift, jumps are load
  for (int m = 0; m < len.n_minutes; ++m) p50_per_minute.push_back(window(s, 60.0 * m, 60.0 * (m + 1)).p50);
  j["latency"] = {{"window_s", win}, {"first", window_json(first)}, {"last", window_json(last)},
                  {"p50_ms_per_minute", p50_per_minute}};
  nlohmann::json per_minute = nlohmann::json::array();
  for (size_t m = 0; m < s.err_sum.size(); ++m)
    per_minute.push_back(s.err_frames[m] ? nlohmann::json(1000.0 * s.err_sum[m] / static_cast<double>(s.err_frames[m])) : nlohmann::json(nullptr));
  j["tracking_mm_per_minute"] = per_minute;
  j["rss_mb"] = {{"start", rss_start / 1e6}, {"setup", t.rss_setup / 1e6}, {"warmup", t.rss_warm / 1e6},
                 {"end", t.rss_end / 1e6}, {"max", t.rss_max / 1e6}, {"growth_after_warmup_kb", (t.rss_end - t.rss_warm) / 1e3}};
  j["trajectory_hash"] = hash;
  return j;
}

void print_summary(const nlohmann::json& j, const SoakRun& r, const Probe& probe, const SoakStats& s,
                   const SoakLength& len, const SoakTally& t, double rss_start, const std::string& hash) {
  const auto& lat = j["latency"];
  const double win = lat["window_s"].get<double>();
  const auto& first = lat["first"];
  const auto& last = lat["last"];
  std::printf("%s, %s, seed %" PRIu64 ": %.1f simulated s (%ld ticks, %.1f s wall), %ld episodes, %ld motions completed, "
              "%ld falls, %ld lost\n", j["policy"].get<std::string>().c_str(), env_name(r.env), r.seed, len.duration, t.ticks,
              t.wall, t.episodes, t.completed, t.falls, t.lost);
  std::printf("non-finite: state %ld, obs %s, actions %ld; policy errors %ld\n", s.nonfinite_state,
              probe.controller_policy() ? std::to_string(s.nonfinite_obs).c_str() : "-", s.nonfinite_actions, s.policy_errors);
  std::printf("tick latency first %.0f s: p50 %.3f p99 %.3f max %.3f ms; last %.0f s: p50 %.3f p99 %.3f max %.3f ms\n", win,
              first["p50_ms"].get<double>(), first["p99_ms"].get<double>(), first["max_ms"].get<double>(), win,
              last["p50_ms"].get<double>(), last["p99_ms"].get<double>(), last["max_ms"].get<double>());
  std::printf("tick latency p50 per minute (ms):");
  for (const auto& v : lat["p50_ms_per_minute"]) std::printf(" %.3f", v.get<double>());
  std::printf("\ntracking error per minute (mm):");
  for (const auto& v : j["tracking_mm_per_minute"]) v.is_null() ? std::printf(" -") : std::printf(" %.1f", v.get<double>());
  std::printf("\nRSS MB: start %.1f, setup %.1f, after %.0f s %.1f, end %.1f (growth %+.0f kB)\ntrajectory hash %s\n",
              rss_start / 1e6, t.rss_setup / 1e6, t.warmup_s, t.rss_warm / 1e6, t.rss_end / 1e6,
              (t.rss_end - t.rss_warm) / 1e3, hash.c_str());
}

// The soak: setup, the stats sized before the first tick, the episodes, the report.
int run(const SoakRun& r, double rss_start) {
  ToolSetup setup = make_tool_setup(r.policy_spec, r.files, r.sim_options);
  const double dt = setup.sim->control_dt();
  SoakLength len;
  len.total_ticks = std::max(1L, std::lround(r.minutes * 60.0 / dt));
  len.duration = static_cast<double>(len.total_ticks) * dt;
  len.n_minutes = static_cast<int>(std::ceil(len.duration / 60.0 - 1e-9));
  SoakStats s;
  s.tick_time.assign(static_cast<size_t>(len.total_ticks), 0.0);
  s.tick_seconds.assign(static_cast<size_t>(len.total_ticks), 0.0);
  s.err_sum.assign(static_cast<size_t>(len.n_minutes), 0.0);
  s.err_frames.assign(static_cast<size_t>(len.n_minutes), 0);
  Probe probe(*setup.policy, s);
  const FrameHook hook = [&](Sim& sm, const hdc::MotionSample& ref) {
    const double t = s.time_offset + sm.time();
    const size_t minute = std::min(static_cast<size_t>(t / 60.0), s.err_sum.size() - 1);
    s.err_sum[minute] += (sm.body_positions() - ref.body_pos).colwise().norm().mean();
    ++s.err_frames[minute];
    s.last_pelvis_z = sm.body_positions()(2, 0);
  };
  const SoakTally t = run_episodes(r, setup, probe, s, hook, len);

  char hash[17];
  std::snprintf(hash, sizeof hash, "%016" PRIx64, s.hash);
  const nlohmann::json j = soak_json(r, setup, probe, s, len, t, rss_start, hash);
  print_summary(j, r, probe, s, len, t, rss_start, hash);
  if (r.json_path) write_json(*r.json_path, j);
  return hdc::cli::kExitOk;
}

std::vector<hdc::cli::Option> options() {
  std::vector<hdc::cli::Option> o = {
      shared_option("policy"),
      {"motions", "DIR", "the motions, chained and looped (one of --motions and --motion)"},
      {"motion", "CSV", "one motion, looped"},
      shared_option("fps"),
      {"minutes", "M", "simulated minutes, in [0.001, 1440]", "10"},
      shared_option("env"),
      shared_option("seed"),
      shared_option("json"),
      {"skip-failed", "", "after a fall start the next motion, not the same one again"},
      shared_option("obs-noise-level"),
      shared_option("sampling")};
  o[3].help += " (with --motion)";
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  const double rss_start = rss_bytes();
  hdc::cli::Args args("hdc-soak",
                      "A long run: a policy tracks motions in MuJoCo for M simulated minutes; reports falls, non-finite "
                      "values, tick latency and RSS over time and a trajectory hash.",
                      options(),
                      "exit status: 0 done (falls are counted, not failures), 1 the run failed (a missing or bad file, "
                      "I/O, the simulation), 2 a usage error");
  SoakRun r;
  return hdc::cli::run_main(args, argc, argv, [&] { r = parse_run(args); }, [&] { return run(r, rss_start); });
}
