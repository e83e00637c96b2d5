// hdc-soak — a long run: a policy tracks reference motions in MuJoCo for M simulated minutes,
// to show there is no drift, no NaN/Inf and no memory growth, and that a seed fixes the
// trajectory.
//
//   hdc-soak --policy FILE.safetensors|oracle|reference_pd (--motions DIR | --motion CSV)
//            [--minutes M (10)] [--env clean|dr|dr_noise] [--seed S] [--json F] [--skip-failed]
//            [--obs-noise-level L] [--sampling stochastic|deterministic]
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

#include "controller_policy.h"
#include "hdc/error.h"
#include "tool_support.h"
#include "track.h"

using namespace hdc::sim;

static const char* kUsage =
    "usage: hdc-soak --policy FILE.safetensors|oracle|reference_pd (--motions DIR | --motion CSV) "
    "[--minutes M] [--env clean|dr|dr_noise] [--seed S] [--json F] [--skip-failed] [--obs-noise-level L] [--sampling stochastic|deterministic]";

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
class Probe final : public Policy {
 public:
  Probe(Policy& inner, SoakStats& s) : inner_(inner), s_(s), ctl_(dynamic_cast<const ControllerPolicy*>(&inner)) {}
  std::string name() const override { return inner_.name(); }
  hdc::Status reset(Sim& sim, const hdc::ReferenceMotion& ref) override { return inner_.reset(sim, ref); }
  hdc::Status act(Sim& sim, const hdc::ReferenceMotion& ref, int tick, Eigen::Ref<Eigen::VectorXd> targets) override {
    const hdc::RobotState& st = sim.state();
    s_.nonfinite_state += count_nonfinite(st.q.data(), st.q.size()) + count_nonfinite(st.qd.data(), st.qd.size()) +
                          count_nonfinite(st.root_pos.data(), 3) + count_nonfinite(st.imu_gyro.data(), 3);
    const auto t0 = Clock::now();
    const hdc::Status status = inner_.act(sim, ref, tick, targets);
    if (s_.n < s_.tick_time.size()) {
      s_.tick_seconds[s_.n] = std::chrono::duration<double>(Clock::now() - t0).count();
      s_.tick_time[s_.n++] = s_.time_offset + sim.time();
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
  Policy& inner_;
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

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc == 2 && std::string(argv[1]) == "--help") {
      std::puts(kUsage);
      return 0;
    }
    const double rss_start = rss_bytes();
    const Args args(argc, argv, {"policy", "motions", "motion", "minutes", "env", "seed", "json", "obs-noise-level", "sampling"}, {"skip-failed"});
    const bool skip_failed = args.has("skip-failed");
    const std::string policy_spec = args.get("policy");
    if (args.has("motions") == args.has("motion")) throw hdc::Error(hdc::Status::InvalidArgument, "give one of --motions DIR or --motion CSV");
    const double minutes = args.has("minutes") ? args.get_double("minutes") : 10.0;
    if (!(minutes > 0.0)) throw hdc::Error(hdc::Status::InvalidArgument, "--minutes must be > 0");
    const Env env = parse_env(args.get_or("env", "clean"));
    const uint64_t seed = args.get_u64("seed", 0);
    const std::vector<std::string> files =
        args.has("motions") ? list_motions(args.get("motions")) : std::vector<std::string>{args.get("motion")};

    ToolSetup setup = make_tool_setup(policy_spec, files, sim_options_from_args(args));
    const std::vector<hdc::ReferenceMotion>& motions = setup.motions;
    Sim& sim = *setup.sim;
    const auto& inner = setup.policy;

    const double dt = sim.control_dt();
    const long total_ticks = std::max(1L, std::lround(minutes * 60.0 / dt));
    const double duration = static_cast<double>(total_ticks) * dt;
    const int n_minutes = static_cast<int>(std::ceil(duration / 60.0 - 1e-9));
    SoakStats s;
    s.tick_time.assign(static_cast<size_t>(total_ticks), 0.0);
    s.tick_seconds.assign(static_cast<size_t>(total_ticks), 0.0);
    s.err_sum.assign(static_cast<size_t>(n_minutes), 0.0);
    s.err_frames.assign(static_cast<size_t>(n_minutes), 0);
    Probe probe(*inner, s);
    const FrameHook hook = [&](Sim& sm, const hdc::MotionSample& ref) {
      const double t = s.time_offset + sm.time();
      const size_t minute = std::min(static_cast<size_t>(t / 60.0), s.err_sum.size() - 1);
      s.err_sum[minute] += (sm.body_positions() - ref.body_pos).colwise().norm().mean();
      ++s.err_frames[minute];
      s.last_pelvis_z = sm.body_positions()(2, 0);
    };

    const double warmup_s = std::min(10.0, duration / 2);
    double rss_warm = 0.0, rss_max = 0.0;
    const double rss_setup = rss_bytes();
    long ticks = 0, episodes = 0, completed = 0, falls = 0, lost = 0;
    size_t mi = 0;
    std::vector<long> runs(motions.size(), 0);  // episodes started per motion
    const auto wall0 = Clock::now();
    while (ticks < total_ticks) {
      const hdc::ReferenceMotion& ref = motions[mi];
      const long left = total_ticks - ticks;
      const int max_frames = left + 1 < ref.num_frames() ? static_cast<int>(left + 1) : 0;
      const TrackResult r = track_motion(sim, probe, ref, motion_name(files[mi]), static_cast<uint64_t>(episodes), hook, max_frames);
      ++episodes;
      ++runs[mi];
      const long n = static_cast<long>(r.tick_seconds.size());
      if (n == 0) throw hdc::Error(hdc::Status::State, "policy '" + inner->name() + "' failed at the first frame of '" + files[mi] + "'");
      ticks += n;
      s.time_offset += static_cast<double>(n) * dt;
      if (r.metrics.success && max_frames == 0) ++completed;
      if (!r.metrics.success) {
        if (s.last_pelvis_z < MetricThresholds{}.min_pelvis_height)
          ++falls;
        else
          ++lost;
      }
      // chained; a failed motion restarts from its start unless --skip-failed
      if (r.metrics.success || skip_failed) mi = (mi + 1) % motions.size();
      if (rss_warm == 0.0 && s.time_offset >= warmup_s) rss_warm = rss_bytes();
      rss_max = std::max(rss_max, rss_bytes());
    }
    const double wall = std::chrono::duration<double>(Clock::now() - wall0).count();
    const double rss_end = rss_bytes();
    const double win = std::min(60.0, duration / 2);
    const Window first = window(s, 0.0, win), last = window(s, duration - win, duration + 1.0);

    char hash[17];
    std::snprintf(hash, sizeof hash, "%016" PRIx64, s.hash);
    nlohmann::json j;
    j["policy"] = inner->name();
    j["env"] = env_name(env);
    j["obs_noise_level"] = setup.options.obs_noise_level;
    j["sampling"] = args.get_or("sampling", "model");
    j["seed"] = seed;
    j["motions"] = files.size();
    j["skip_failed"] = skip_failed;
    nlohmann::json per = nlohmann::json::object();
    for (size_t i = 0; i < files.size(); ++i) per[motion_name(files[i])] = runs[i];
    j["episodes_per_motion"] = per;
    j["sim_seconds"] = duration;
    j["wall_seconds"] = wall;
    j["ticks"] = ticks;
    j["episodes"] = episodes;
    j["motions_completed"] = completed;
    j["falls"] = falls;
    j["lost"] = lost;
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
    for (int m = 0; m < n_minutes; ++m) p50_per_minute.push_back(window(s, 60.0 * m, 60.0 * (m + 1)).p50);
    j["latency"] = {{"window_s", win}, {"first", window_json(first)}, {"last", window_json(last)},
                    {"p50_ms_per_minute", p50_per_minute}};
    nlohmann::json per_minute = nlohmann::json::array();
    for (size_t m = 0; m < s.err_sum.size(); ++m)
      per_minute.push_back(s.err_frames[m] ? nlohmann::json(1000.0 * s.err_sum[m] / static_cast<double>(s.err_frames[m])) : nlohmann::json(nullptr));
    j["tracking_mm_per_minute"] = per_minute;
    j["rss_mb"] = {{"start", rss_start / 1e6}, {"setup", rss_setup / 1e6}, {"warmup", rss_warm / 1e6},
                   {"end", rss_end / 1e6}, {"max", rss_max / 1e6}, {"growth_after_warmup_kb", (rss_end - rss_warm) / 1e3}};
    j["trajectory_hash"] = hash;

    std::printf("%s, %s, seed %" PRIu64 ": %.1f simulated s (%ld ticks, %.1f s wall), %ld episodes, %ld motions completed, "
                "%ld falls, %ld lost\n", inner->name().c_str(), env_name(env), seed, duration, ticks, wall, episodes,
                completed, falls, lost);
    std::printf("non-finite: state %ld, obs %s, actions %ld; policy errors %ld\n", s.nonfinite_state,
                probe.controller_policy() ? std::to_string(s.nonfinite_obs).c_str() : "-", s.nonfinite_actions, s.policy_errors);
    std::printf("tick latency first %.0f s: p50 %.3f p99 %.3f max %.3f ms; last %.0f s: p50 %.3f p99 %.3f max %.3f ms\n", win,
                first.p50, first.p99, first.max, win, last.p50, last.p99, last.max);
    std::printf("tick latency p50 per minute (ms):");
    for (const auto& v : p50_per_minute) std::printf(" %.3f", v.get<double>());
    std::printf("\ntracking error per minute (mm):");
    for (const auto& v : per_minute) v.is_null() ? std::printf(" -") : std::printf(" %.1f", v.get<double>());
    std::printf("\nRSS MB: start %.1f, setup %.1f, after %.0f s %.1f, end %.1f (growth %+.0f kB)\ntrajectory hash %s\n",
                rss_start / 1e6, rss_setup / 1e6, warmup_s, rss_warm / 1e6, rss_end / 1e6, (rss_end - rss_warm) / 1e3, hash);
    if (args.has("json")) write_json(args.get("json"), j);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hdc-soak: %s\n", e.what());
    return 1;
  }
}
