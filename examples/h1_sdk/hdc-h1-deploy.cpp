// hdc-h1-deploy — runs the H1 deployment phases in a real-time loop.
//
//   hdc-h1-deploy --dry-run SECONDS [options]      against the built-in fake robot (no SDK)
//   hdc-h1-deploy --net IFACE [options]            on the robot (needs -DHDC_WITH_UNITREE_SDK2=ON)
// `hdc-h1-deploy --help` lists the options (docs/deployment.md). --policy FILE --motion CSV run the
// HDC controller tracking a motion (without them the control phase holds the pose); a model with
// the latency observation term needs --latency-ms, the robot's measured control latency.
// Phases: zero torque → blend to the home pose → control → damping on any fault. Ctrl-C: e-stop (damping) for 0.5 s, then exit.
// Prints phase changes and safety flags as they happen, then the loop statistics.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "cli.h"
#include "h1_adapter.h"
#include "hdc_policy.h"
#include "hdc/data_path.h"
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

// What the command line asks for.
struct DeployOptions {
  std::string spec_path, net, policy_path, motion_path;  // spec_path "": robots/h1/h1.json by hdc::data_path
  uint64_t seed = 0;
  double dry_run = -1.0, latency_ms = -1.0;  // < 0: not given
  bool manual = false;
  hdc::h1::AdapterConfig config;
};

std::vector<hdc::cli::Option> options() {
  using hdc::cli::num;
  const hdc::h1::AdapterConfig d;
  return {
      {"dry-run", "SECONDS", "run against the built-in fake robot for SECONDS, in [0, 86400] (one of --dry-run and --net)"},
      {"net", "IFACE", "run on the robot through the Unitree SDK2 on network interface IFACE"},
      {"policy", "FILE", "the HDC model (.safetensors) that tracks --motion", "hold the pose"},
      {"motion", "CSV", "the reference motion the model tracks (with --policy)"},
      {"seed", "N", "the controller's sampling seed, an integer >= 0", "0"},
      {"latency-ms", "MS", "the robot's measured control latency (state read to target applied), in [0, 1000]; "
                           "required by models with the latency observation term"},
      {"spec", "FILE", "robot spec", "the shipped robots/h1/h1.json"},
      {"period", "S", "loop period [s], in [0.001, 1]", num(d.dt)},
      {"zero-torque", "S", "least time limp before the blend [s], in [0, 600]", num(d.zero_torque_s)},
      {"blend", "S", "duration of the blend to the home pose [s], in [0.01, 600]", num(d.blend_s)},
      {"manual-start", "", "wait for Enter before the blend"},
  };
}

DeployOptions parse_options(const hdc::cli::Args& args) {
  DeployOptions o;
  o.spec_path = args.get_or("spec", o.spec_path);
  o.policy_path = args.get_or("policy", o.policy_path);
  o.motion_path = args.get_or("motion", o.motion_path);
  o.seed = args.get_u64("seed", o.seed);
  o.latency_ms = args.get_double_in("latency-ms", o.latency_ms, 0, 1000);
  o.net = args.get_or("net", o.net);
  o.dry_run = args.get_double_in("dry-run", o.dry_run, 0, 86400);
  o.config.dt = args.get_double_in("period", o.config.dt, 0.001, 1);
  o.config.zero_torque_s = args.get_double_in("zero-torque", o.config.zero_torque_s, 0, 600);
  o.config.blend_s = args.get_double_in("blend", o.config.blend_s, 0.01, 600);
  o.manual = args.has("manual-start");
  if ((o.dry_run >= 0.0) == args.has("net"))
    throw hdc::Error(hdc::Status::InvalidArgument, "give exactly one of --dry-run SECONDS and --net IFACE");
  if (o.policy_path.empty() != o.motion_path.empty())
    throw hdc::Error(hdc::Status::InvalidArgument, "--policy and --motion go together");
#ifndef HDC_WITH_UNITREE_SDK2
  if (args.has("net"))
    throw hdc::Error(hdc::Status::InvalidArgument,
                     "built without the Unitree SDK2: reconfigure with -DHDC_WITH_UNITREE_SDK2=ON, or use --dry-run");
#endif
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
  throw hdc::Error(hdc::Status::Internal, "no transport for --net without the Unitree SDK2");  // refused by parse_options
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

// What runs: the robot model and the HDC controller (none: the control phase holds the pose),
// loaded before the loop, so that a model that needs --latency-ms is a usage error.
struct Loaded {
  std::shared_ptr<const hdc::RobotModel> model;
  std::unique_ptr<hdc::h1::HdcPolicy> hdc_policy;
};

Loaded load(const DeployOptions& o) {
  Loaded l;
  l.model = hdc::RobotModel::load(o.spec_path.empty() ? hdc::data_path("robots/h1/h1.json") : o.spec_path);
  l.hdc_policy = make_hdc_policy(o, l.model);
  return l;
}

// Runs the phases in the loop, prints the statistics. Throws hdc::Error.
int run(const DeployOptions& o, const Loaded& l) {
  const auto& model = l.model;
  hdc::h1::HoldPosePolicy hold;
  hdc::Policy& policy = l.hdc_policy ? static_cast<hdc::Policy&>(*l.hdc_policy) : hold;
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
  return hdc::cli::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  hdc::cli::Args args("hdc-h1-deploy",
                      "Runs the H1 deployment phases (zero torque, blend to the home pose, control, damping on any "
                      "fault) in a real-time loop, against the built-in fake robot (--dry-run) or the robot (--net).",
                      options());
  DeployOptions o;
  Loaded loaded;
  return hdc::cli::run_main(
      args, argc, argv, [&] { o = parse_options(args); loaded = load(o); }, [&] { return run(o, loaded); });
}
