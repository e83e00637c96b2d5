// hdc-h1-deploy — runs the H1 deployment phases in a real-time loop.
//
//   hdc-h1-deploy --dry-run SECONDS [options]      against the built-in fake robot (no SDK)
//   hdc-h1-deploy --net IFACE [options]            on the robot (needs -DHDC_WITH_UNITREE_SDK2=ON)
// Options: --policy FILE.safetensors --motion CSV (the HDC controller tracking a reference motion;
//          without them the control phase holds the pose), --seed N,
//          --latency-ms MS (the robot's measured control latency; required by models with the
//          latency observation term), --spec FILE (robot spec, default robots/h1/h1.json), --period S (loop period, 0.02),
//          --zero-torque S (1.0), --blend S (3.0), --manual-start (wait for Enter before the blend)
// Phases: zero torque → blend to the home pose → control → damping on any fault. Ctrl-C: e-stop (damping) for 0.5 s, then exit.
// Prints phase changes and safety flags as they happen, then the loop statistics.
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <thread>

#include "h1_adapter.h"
#include "hdc_policy.h"
#include "hdc/model.h"
#include "hdc/motion.h"
#include "hdc/error.h"
#include "rt_loop.h"
#include "transport.h"
#ifdef HDC_WITH_UNITREE_SDK2
#include "unitree_transport.h"
#endif

namespace {

std::atomic<bool> g_interrupted{false};
void on_signal(int) { g_interrupted = true; }

[[noreturn]] void die(const std::string& msg) {
  std::fprintf(stderr, "hdc-h1-deploy: %s\n", msg.c_str());
  std::exit(2);
}

double parse_seconds(const char* flag, const char* text) {
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || *end != '\0' || !(v >= 0.0) || v > 1e6) die(std::string(flag) + ": not a duration: '" + text + "'");
  return v;
}

uint64_t parse_seed(const char* text) {
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(text, &end, 10);
  if (end == text || *end != '\0' || errno == ERANGE || text[0] == '-' || text[0] == '+' || text[0] == ' ')
    die(std::string("--seed needs an integer in [0, 18446744073709551615], got '") + text + "'");
  return static_cast<uint64_t>(v);
}

// What the command line asks for.
struct DeployOptions {
  std::string spec_path = std::string(HDC_ROBOTS_DIR) + "/h1/h1.json", net, policy_path, motion_path;
  uint64_t seed = 0;
  double dry_run = -1.0, latency_ms = -1.0;
  bool manual = false;
  hdc::h1::AdapterConfig config;
};

const char* kUsage =
    "usage: hdc-h1-deploy (--dry-run SECONDS | --net IFACE) [--policy FILE --motion CSV] "
    "[--seed N] [--latency-ms MS] [--spec FILE] [--period S] [--zero-torque S] [--blend S] [--manual-start]\n";

// Parses argv (exits 2 with a one-line reason on a usage error, 0 after --help).
DeployOptions parse_options(int argc, char** argv) {
  DeployOptions o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) die(a + " needs a value");
      return argv[++i];
    };
    if (a == "--spec") o.spec_path = value();
    else if (a == "--policy") o.policy_path = value();
    else if (a == "--motion") o.motion_path = value();
    else if (a == "--seed") o.seed = parse_seed(value());
    else if (a == "--latency-ms") o.latency_ms = parse_seconds("--latency-ms", value());
    else if (a == "--net") o.net = value();
    else if (a == "--dry-run") o.dry_run = parse_seconds("--dry-run", value());
    else if (a == "--period") o.config.dt = parse_seconds("--period", value());
    else if (a == "--zero-torque") o.config.zero_torque_s = parse_seconds("--zero-torque", value());
    else if (a == "--blend") o.config.blend_s = parse_seconds("--blend", value());
    else if (a == "--manual-start") o.manual = true;
    else if (a == "-h" || a == "--help") {
      std::printf("%s", kUsage);
      std::exit(0);
    } else die("unknown argument '" + a + "' (try --help)");
  }
  if ((o.dry_run >= 0.0) == !o.net.empty()) die("give exactly one of --dry-run SECONDS and --net IFACE");
  if (o.policy_path.empty() != o.motion_path.empty()) die("--policy and --motion go together");
  o.config.auto_start = !o.manual;
  return o;
}

// The HDC controller tracking --motion, or none (the control phase then holds the pose).
std::unique_ptr<hdc::h1::HdcPolicy> make_hdc_policy(const DeployOptions& o,
                                                    const std::shared_ptr<const hdc::RobotModel>& model) {
  if (o.policy_path.empty()) return nullptr;
  hdc::ControllerParams params;
  params.seed = o.seed;
  return std::make_unique<hdc::h1::HdcPolicy>(hdc::Model::load(o.policy_path), o.policy_path, model,
                                              hdc::ReferenceMotion::load_csv(o.motion_path, model), params,
                                              o.latency_ms < 0 ? -1.0 : o.latency_ms * 1e-3);
}

// The robot: the built-in fake one for --dry-run (returned in *fake too), else the SDK2's.
std::unique_ptr<hdc::h1::Transport> make_transport(const DeployOptions& o, hdc::h1::FakeRobot** fake) {
  *fake = nullptr;
  if (o.dry_run >= 0.0) {
    auto f = std::make_unique<hdc::h1::FakeRobot>();
    f->advance(0.0, hdc::h1::monotonic_now());
    *fake = f.get();
    return f;
  }
#ifdef HDC_WITH_UNITREE_SDK2
  return std::make_unique<hdc::h1::UnitreeTransport>(o.net);
#else
  die("built without the Unitree SDK2: reconfigure with -DHDC_WITH_UNITREE_SDK2=ON, or use --dry-run");
#endif
}

// The real-time loop until the dry run's end or Ctrl-C (then 0.5 s of damping); prints phase
// changes and safety flags as they happen. Returns the ticks without a new state.
uint64_t run_loop(const DeployOptions& o, hdc::h1::H1Adapter& adapter, hdc::h1::Transport& transport,
                  hdc::h1::FakeRobot* fake, hdc::h1::RtLoop& loop) {
  std::atomic<bool> stop{false};
  hdc::h1::LowState state{};
  hdc::h1::LowCmd cmd{};
  hdc::h1::Phase last_phase = adapter.phase();
  uint32_t last_flags = 0;
  double start = -1.0, stop_at = -1.0;
  uint64_t no_state_ticks = 0;
  loop.run(
      [&](double now, uint64_t) {
        if (start < 0.0) start = now;
        if (g_interrupted && stop_at < 0.0) {
          adapter.request_estop();
          stop_at = now + 0.5;  // keep sending damping for a moment
        }
        if (o.dry_run >= 0.0 && stop_at < 0.0 && now - start >= o.dry_run) stop_at = now;
        hdc::h1::TickReport r;
        if (!hdc::h1::step_once(transport, adapter, now, state, cmd, r)) {
          ++no_state_ticks;
        } else if (r.phase != last_phase || (r.safety & ~hdc::kSafetyEstopLatched) != last_flags) {
          char flags[160];
          hdc::safety_flags_str(r.safety, flags, sizeof flags);
          std::printf("t=%8.3f  %-11s  %s\n", now - start, hdc::h1::phase_name(r.phase), flags);
          last_phase = r.phase;
          last_flags = r.safety & ~hdc::kSafetyEstopLatched;
        }
        if (fake) fake->advance(o.config.dt, now + o.config.dt);
        return stop_at < 0.0 || now < stop_at;
      },
      stop);
  return no_state_ticks;
}

void print_stats(const hdc::h1::RtStats& s, const hdc::h1::H1Adapter& adapter, uint64_t no_state_ticks) {
  std::printf("ticks %llu  overruns %llu  missed %llu  max tick %.3f ms  max wake-up delay %.3f ms  "
              "no-state ticks %llu\n",
              static_cast<unsigned long long>(s.ticks), static_cast<unsigned long long>(s.overruns),
              static_cast<unsigned long long>(s.missed_periods), s.max_tick_s * 1e3, s.max_wake_late_s * 1e3,
              static_cast<unsigned long long>(no_state_ticks));
  const uint64_t* pt = adapter.phase_ticks();
  std::printf("ticks per phase: zero_torque %llu  blend %llu  control %llu  damping %llu\n",
              static_cast<unsigned long long>(pt[0]), static_cast<unsigned long long>(pt[1]),
              static_cast<unsigned long long>(pt[2]), static_cast<unsigned long long>(pt[3]));
}

// Loads everything, runs the phases in the loop, prints the statistics. Throws hdc::Error.
void run(const DeployOptions& o) {
  const auto model = hdc::RobotModel::load(o.spec_path);
  hdc::h1::HoldPosePolicy hold;
  std::unique_ptr<hdc::h1::HdcPolicy> hdc_policy = make_hdc_policy(o, model);
  hdc::Policy& policy = hdc_policy ? static_cast<hdc::Policy&>(*hdc_policy) : hold;
  hdc::h1::H1Adapter adapter(model, policy, o.config);
  hdc::h1::FakeRobot* fake = nullptr;
  std::unique_ptr<hdc::h1::Transport> transport = make_transport(o, &fake);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  if (o.manual) {
    std::printf("zero torque; press Enter to blend to the home pose\n");
    std::thread([&adapter] {
      std::getchar();
      adapter.request_start();
    }).detach();
  }
  std::string why;
  if (!hdc::h1::make_realtime(80, &why)) std::printf("note: not real-time (%s)\n", why.c_str());
  hdc::h1::RtLoop loop(o.config.dt);
  const uint64_t no_state_ticks = run_loop(o, adapter, *transport, fake, loop);
  print_stats(loop.stats(), adapter, no_state_ticks);
}

}  // namespace

int main(int argc, char** argv) {
  const DeployOptions options = parse_options(argc, argv);
  try {
    run(options);
  } catch (const hdc::Error& e) {
    die(e.what());
  }
  return 0;
}
