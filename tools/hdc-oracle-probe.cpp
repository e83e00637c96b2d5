// hdc-oracle-probe — runs the oracle on the built-in demo references in a bare MuJoCo loop
// (PD at every sim step, optional latency and crude perturbations) and prints per-motion
// tracking figures. A development probe for docs/oracle.md; hdc-eval is the real evaluation.
// `hdc-oracle-probe --help` lists the options (docs/tools.md).
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli.h"
#include "demo_references.h"
#include "hdc/error.h"
#include "hdc/input_file.h"
#include "oracle.h"
#include "oracle_policy.h"
#include "tool_support.h"

using namespace hdc::sim;

namespace {

// What the command line asks for. Tuning values <= 0 (--dob: < 0) keep the oracle's defaults;
// --oracle-latency-ms < 0 = the plant's latency.
struct ProbeRun {
  std::string robot, scene;  // --robot, --scene or the shipped H1's
  double seconds = 15, latency_ms = 0, oracle_latency_ms = -1, mass_scale = 1, kp_scale = 1, push = 0;
  double dob = -1, r_action = -1, w_joint = -1, w_tilt = -1;
};

ProbeRun parse_run(const Args& args) {
  ProbeRun r;
  // Every number with its range, checked here (docs/reliability.md, "Value ranges").
  r.seconds = args.get_double_in("seconds", r.seconds, 0.1, 3600);
  r.latency_ms = args.get_double_in("latency-ms", r.latency_ms, 0, 1000);
  r.oracle_latency_ms = args.get_double_in("oracle-latency-ms", r.oracle_latency_ms, -1000, 1000);
  r.mass_scale = args.get_double_in("mass-scale", r.mass_scale, 0.01, 100);
  r.kp_scale = args.get_double_in("kp-scale", r.kp_scale, 0, 100);
  r.push = args.get_double_in("push", r.push, 0, 100);
  r.r_action = args.get_double_in("r-action", r.r_action, -1e6, 1e6);
  r.w_joint = args.get_double_in("w-joint", r.w_joint, -1e6, 1e6);
  r.dob = args.get_double_in("dob", r.dob, -1e6, 1e6);
  r.w_tilt = args.get_double_in("w-tilt", r.w_tilt, -1e6, 1e6);
  r.robot = args.has("robot") ? args.get("robot") : default_spec_path();
  r.scene = args.has("scene") ? args.get("scene") : default_scene_path();
  return r;
}

std::vector<hdc::cli::Option> options() {
  using hdc::cli::num;
  const ProbeRun d;
  return {
      {"robot", "SPEC.json", "robot spec", "the shipped robots/h1/h1.json"},
      {"scene", "MJCF.xml", "MuJoCo scene", "the shipped robots/h1/h1.xml"},
      {"seconds", "S", "seconds per demo motion, in [0.1, 3600]", num(d.seconds)},
      {"latency-ms", "L", "the plant's control latency [ms], in [0, 1000]", num(d.latency_ms)},
      {"oracle-latency-ms", "L", "the latency the oracle models [ms], in [-1000, 1000]; < 0: the plant's", num(d.oracle_latency_ms)},
      {"mass-scale", "F", "the plant's masses and inertias times F, in [0.01, 100]", num(d.mass_scale)},
      {"kp-scale", "F", "the plant's PD stiffness times F, in [0, 100]", num(d.kp_scale)},
      {"push", "N", "a crude velocity kick every 5 s, in [0, 100]", num(d.push)},
      {"r-action", "R", "the oracle's action weight; <= 0: its default", num(d.r_action)},
      {"w-joint", "W", "the oracle's joint-tracking weight; <= 0: its default", num(d.w_joint)},
      {"w-tilt", "W", "the oracle's root tilt and height weight; <= 0: its default", num(d.w_tilt)},
      {"dob", "T", "the disturbance observer's time constant [s]; < 0: the oracle's default", num(d.dob)},
  };
}

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

// The spec's full body set on the MuJoCo model: per body the MuJoCo body it rides on and the
// offset in that body's frame (zero for a real body, the spec's offset for an extended one).
struct ScoredBodies {
  std::vector<int> body;
  std::vector<Eigen::Vector3d> offset;
  int size() const { return static_cast<int>(body.size()); }
};

ScoredBodies full_body_set(const mjModel* m, const hdc::RobotSpec& spec, const std::string& scene) {
  ScoredBodies s;
  for (const auto& name : spec.full) {
    std::string on = name;
    Eigen::Vector3d offset = Eigen::Vector3d::Zero();
    for (const auto& e : spec.extended_bodies)
      if (e.name == name) on = e.parent, offset = e.offset;
    const int b = mj_name2id(m, mjOBJ_BODY, on.c_str());
    if (b < 0) throw hdc::Error(hdc::Status::Format, "MuJoCo scene '" + scene + "' has no body '" + on + "'");
    s.body.push_back(b);
    s.offset.push_back(offset);
  }
  return s;
}

// World positions of the set's bodies (3 per body).
void body_positions(const ScoredBodies& set, const mjData* d, std::vector<double>& out) {
  out.resize(static_cast<std::size_t>(3 * set.size()));
  for (int k = 0; k < set.size(); ++k) {
    const int b = set.body[static_cast<std::size_t>(k)];
    const Eigen::Vector3d& o = set.offset[static_cast<std::size_t>(k)];
    const double* R = d->xmat + 9 * b;
    for (int r = 0; r < 3; ++r) out[3 * k + r] = d->xpos[3 * b + r] + R[3 * r] * o.x() + R[3 * r + 1] * o.y() + R[3 * r + 2] * o.z();
  }
}

// One demo motion on the perturbed plant (latency queue of `lat` sim steps, PD at every sim
// step with the kp scale); prints its line.
void probe_motion(const ProbeRun& r, const mjModel* m, mjModel* plant, mjData* d, mjData* refd, Oracle& oracle,
                  DemoReferences& demos, const ScoredBodies& set, DemoMotion mo, int lat) {
  const OracleConfig& cfg = oracle.config();
  const int nj = oracle.num_joints(), nb = set.size();
  const double dt = m->opt.timestep;
  std::vector<int> qa(nj), da(nj);
  for (int i = 0; i < nj; ++i) {
    const int j = mj_name2id(m, mjOBJ_JOINT, cfg.joint_names[i].c_str());
    qa[i] = m->jnt_qposadr[j];
    da[i] = m->jnt_dofadr[j];
  }
  hdc::MotionSample ref;
  demos.sample(mo, 0, ref);
  mj_resetData(plant, d);
  d->qpos[2] = ref.root_pos.z();
  for (int i = 0; i < nj; ++i) d->qpos[qa[i]] = ref.q[i];
  mj_forward(plant, d);
  oracle.reset(d, cfg.latency_steps);
  std::vector<std::vector<double>> queue(lat + 1, std::vector<double>(ref.q.data(), ref.q.data() + nj));
  std::vector<double> a(nj), rb, pb;
  double sum_g = 0, sum_l = 0, max_mean = 0;
  long frames = 0;
  bool ok = true;
  double fell_at = -1;
  const int ticks = static_cast<int>(r.seconds / (dt * cfg.decimation));
  for (int k = 0; k < ticks && ok; ++k) {
    const double t = d->time;
    demos.sample(mo, t + oracle.lookahead(), ref);
    const hdc::Status st = oracle.act(plant, d, ref, a.data());
    if (st != hdc::Status::Ok) throw hdc::Error(st, std::string("oracle act failed on ") + demo_motion_name(mo));
    if (r.push > 0 && k % 250 == 125) d->qvel[0] += r.push / 10, d->qvel[1] += r.push / 20;  // crude velocity kick
    for (int s = 0; s < cfg.decimation; ++s) {
      queue.erase(queue.begin());
      queue.push_back(a);
      const std::vector<double>& ap = queue.front();
      for (int i = 0; i < nj; ++i) {
        double tq = r.kp_scale * cfg.kp[i] * (ap[i] - d->qpos[qa[i]]) - cfg.kd[i] * d->qvel[da[i]];
        const double lim = m->actuator_ctrlrange[2 * i + 1];
        d->ctrl[i] = std::fmax(-lim, std::fmin(lim, tq));
      }
      mj_step(plant, d);
    }
    // metrics against the reference at the current time
    demos.sample(mo, d->time, ref);
    mj_resetData(plant, refd);
    refd->qpos[0] = ref.root_pos.x(); refd->qpos[1] = ref.root_pos.y(); refd->qpos[2] = ref.root_pos.z();
    for (int i = 0; i < nj; ++i) refd->qpos[qa[i]] = ref.q[i];
    mj_kinematics(plant, refd);
    body_positions(set, d, pb);
    body_positions(set, refd, rb);
    double mg = 0, ml = 0;
    for (int b = 0; b < nb; ++b) {
      double eg = 0, el = 0;
      for (int c = 0; c < 3; ++c) {
        eg += std::pow(pb[3 * b + c] - rb[3 * b + c], 2);
        el += std::pow((pb[3 * b + c] - pb[c]) - (rb[3 * b + c] - rb[c]), 2);
      }
      mg += std::sqrt(eg) / nb;
      ml += std::sqrt(el) / nb;
    }
    sum_g += mg; sum_l += ml; ++frames;
    max_mean = std::fmax(max_mean, mg);
    if (mg > 0.5 || d->qpos[2] < 0.5) { ok = false; fell_at = d->time; }
  }
  std::printf("%-14s %s  frames %5ld  E_g-mpjpe %6.1f mm  E_mpjpe %6.1f mm  max mean dist %6.1f mm  pelvis z %.3f%s\n",
              demo_motion_name(mo), ok ? "OK  " : "FAIL", frames, 1000 * sum_g / frames, 1000 * sum_l / frames,
              1000 * max_mean, d->qpos[2], ok ? "" : (" fell at " + std::to_string(fell_at)).c_str());
}

// The oracle built on the nominal scene, then the three demo motions on the perturbed plant.
int run(const ProbeRun& r) {
  char err[1000] = "";
  (void)hdc::check_input_file(r.scene, "MuJoCo scene", hdc::kMaxSceneFileBytes);  // never a FIFO to MuJoCo
  ModelPtr m(mj_loadXML(r.scene.c_str(), nullptr, err, sizeof err));
  if (!m) throw hdc::Error(hdc::Status::IO, r.scene + ": " + err);
  const hdc::RobotSpec spec = hdc::RobotSpec::load(r.robot);
  OracleConfig cfg = oracle_config_for(RobotConfig::from_spec(spec));
  DemoReferences demos(spec);
  const ScoredBodies set = full_body_set(m.get(), spec, r.scene);
  const double dt = m->opt.timestep;
  const int lat = static_cast<int>(std::lround(r.latency_ms / 1000 / dt));
  if (r.r_action > 0) cfg.r_action = r.r_action;
  if (r.dob >= 0) cfg.dob_time_constant = r.dob;
  if (r.w_joint > 0) cfg.w_joint = r.w_joint;
  if (r.w_tilt > 0) cfg.w_root_tilt = cfg.w_root_height = r.w_tilt;
  cfg.latency_steps =
      static_cast<int>(std::lround((r.oracle_latency_ms < 0 ? r.latency_ms : r.oracle_latency_ms) / 1000 / dt));
  Oracle oracle(m.get(), cfg);
  std::printf("oracle: closed-loop spectral radius %.4f (latency model %d steps)\n", oracle.closed_loop_radius(),
              cfg.latency_steps);
  // Perturbed plant: scaled masses/inertias (the oracle keeps the nominal model).
  ModelPtr plant(mj_copyModel(nullptr, m.get()));
  for (int b = 1; b < plant->nbody; ++b) {
    plant->body_mass[b] *= r.mass_scale;
    for (int k = 0; k < 3; ++k) plant->body_inertia[3 * b + k] *= r.mass_scale;
  }
  DataPtr d(mj_makeData(plant.get())), refd(mj_makeData(plant.get()));
  for (DemoMotion mo : {DemoMotion::ArmWaves, DemoMotion::KneeBends, DemoMotion::BoxingTwist})
    probe_motion(r, m.get(), plant.get(), d.get(), refd.get(), oracle, demos, set, mo, lat);
  return hdc::cli::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  hdc::cli::Args args("hdc-oracle-probe",
                      "Runs the oracle on the three built-in demo references in a bare MuJoCo loop (a development probe; "
                      "hdc-eval is the evaluation) and prints per-motion figures.",
                      options());
  ProbeRun r;
  return hdc::cli::run_main(args, argc, argv, [&] { r = parse_run(args); }, [&] { return run(r); });
}
