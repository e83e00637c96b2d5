// hdc-oracle-probe — runs the oracle on the built-in demo references in a bare MuJoCo loop
// (PD at every sim step, optional latency and crude perturbations) and prints per-motion
// tracking figures. A development probe for docs/oracle.md; hdc-eval is the real evaluation.
//   hdc-oracle-probe [--scene XML] [--seconds S] [--latency-ms L] [--oracle-latency-ms L]
//                    [--mass-scale F] [--kp-scale F] [--push N]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "demo_references.h"
#include "oracle.h"
#include "oracle_policy.h"

using namespace hdc::sim;

namespace {
// The 23-body set: 20 real bodies + hands (0.3 m along the elbow's x) + head (0.75 m over the pelvis).
void bodies(const mjModel* m, const mjData* d, std::vector<double>& out) {
  static const char* names[20] = {"pelvis", "left_hip_yaw_link", "left_hip_roll_link", "left_hip_pitch_link",
                                  "left_knee_link", "left_ankle_link", "right_hip_yaw_link", "right_hip_roll_link",
                                  "right_hip_pitch_link", "right_knee_link", "right_ankle_link", "torso_link",
                                  "left_shoulder_pitch_link", "left_shoulder_roll_link", "left_shoulder_yaw_link",
                                  "left_elbow_link", "right_shoulder_pitch_link", "right_shoulder_roll_link",
                                  "right_shoulder_yaw_link", "right_elbow_link"};
  out.resize(69);
  auto ext = [&](int k, const char* parent, double ox, double oy, double oz) {
    const int b = mj_name2id(m, mjOBJ_BODY, parent);
    const double* R = d->xmat + 9 * b;
    for (int r = 0; r < 3; ++r) out[3 * k + r] = d->xpos[3 * b + r] + R[3 * r] * ox + R[3 * r + 1] * oy + R[3 * r + 2] * oz;
  };
  for (int k = 0; k < 20; ++k) ext(k, names[k], 0, 0, 0);
  ext(20, "left_elbow_link", 0.3, 0, 0);
  ext(21, "right_elbow_link", 0.3, 0, 0);
  ext(22, "pelvis", 0, 0, 0.75);
}
}  // namespace

int main(int argc, char** argv) {
  std::string scene = std::string(HDC_ROBOTS_DIR) + "/h1/h1.xml";
  double seconds = 15, latency_ms = 0, oracle_latency_ms = -1, mass_scale = 1, kp_scale = 1, push = 0;
  double dob = -1, r_action = -1, w_joint = -1, w_tilt = -1;
  for (int i = 1; i < argc; ++i) {
    auto val = [&]() -> const char* {
      if (i + 1 >= argc) { std::fprintf(stderr, "hdc-oracle-probe: %s needs a value\n", argv[i]); std::exit(2); }
      return argv[++i];
    };
    if (!std::strcmp(argv[i], "--scene")) scene = val();
    else if (!std::strcmp(argv[i], "--seconds")) seconds = std::atof(val());
    else if (!std::strcmp(argv[i], "--latency-ms")) latency_ms = std::atof(val());
    else if (!std::strcmp(argv[i], "--oracle-latency-ms")) oracle_latency_ms = std::atof(val());
    else if (!std::strcmp(argv[i], "--mass-scale")) mass_scale = std::atof(val());
    else if (!std::strcmp(argv[i], "--kp-scale")) kp_scale = std::atof(val());
    else if (!std::strcmp(argv[i], "--push")) push = std::atof(val());
    else if (!std::strcmp(argv[i], "--r-action")) r_action = std::atof(val());
    else if (!std::strcmp(argv[i], "--w-joint")) w_joint = std::atof(val());
    else if (!std::strcmp(argv[i], "--dob")) dob = std::atof(val());
    else if (!std::strcmp(argv[i], "--w-tilt")) w_tilt = std::atof(val());
    else { std::fprintf(stderr, "hdc-oracle-probe: unknown option %s\n", argv[i]); return 2; }
  }
  char err[1000] = "";
  mjModel* m = mj_loadXML(scene.c_str(), nullptr, err, sizeof err);
  if (!m) { std::fprintf(stderr, "hdc-oracle-probe: %s: %s\n", scene.c_str(), err); return 1; }
  const hdc::RobotSpec spec = hdc::RobotSpec::load(default_spec_path());
  OracleConfig cfg = oracle_config_for(RobotConfig::from_spec(spec));
  DemoReferences demos(spec);
  const double dt = m->opt.timestep;
  const int lat = static_cast<int>(std::lround(latency_ms / 1000 / dt));
  if (r_action > 0) cfg.r_action = r_action;
  if (dob >= 0) cfg.dob_time_constant = dob;
  if (w_joint > 0) cfg.w_joint = w_joint;
  if (w_tilt > 0) cfg.w_root_tilt = cfg.w_root_height = w_tilt;
  cfg.latency_steps = static_cast<int>(std::lround((oracle_latency_ms < 0 ? latency_ms : oracle_latency_ms) / 1000 / dt));
  try {
    Oracle oracle(m, cfg);
    std::printf("oracle: closed-loop spectral radius %.4f (latency model %d steps)\n", oracle.closed_loop_radius(), cfg.latency_steps);
    // Perturbed plant: scaled masses/inertias (the oracle keeps the nominal model).
    mjModel* plant = mj_copyModel(nullptr, m);
    for (int b = 1; b < plant->nbody; ++b) {
      plant->body_mass[b] *= mass_scale;
      for (int k = 0; k < 3; ++k) plant->body_inertia[3 * b + k] *= mass_scale;
    }
    mjData* d = mj_makeData(plant);
    mjData* refd = mj_makeData(plant);
    const int nj = static_cast<int>(cfg.joint_names.size());
    std::vector<int> qa(nj), da(nj);
    for (int i = 0; i < nj; ++i) {
      const int j = mj_name2id(m, mjOBJ_JOINT, cfg.joint_names[i].c_str());
      qa[i] = m->jnt_qposadr[j];
      da[i] = m->jnt_dofadr[j];
    }
    for (DemoMotion mo : {DemoMotion::ArmWaves, DemoMotion::KneeBends, DemoMotion::BoxingTwist}) {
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
      const int ticks = static_cast<int>(seconds / (dt * cfg.decimation));
      for (int k = 0; k < ticks && ok; ++k) {
        const double t = d->time;
        demos.sample(mo, t + oracle.lookahead(), ref);
        if (oracle.act(plant, d, ref, a.data()) != hdc::Status::Ok) { std::fprintf(stderr, "act failed\n"); return 1; }
        if (push > 0 && k % 250 == 125) d->qvel[0] += push / 10, d->qvel[1] += push / 20;  // crude velocity kick
        for (int s = 0; s < cfg.decimation; ++s) {
          queue.erase(queue.begin());
          queue.push_back(a);
          const std::vector<double>& ap = queue.front();
          for (int i = 0; i < nj; ++i) {
            double tq = kp_scale * cfg.kp[i] * (ap[i] - d->qpos[qa[i]]) - cfg.kd[i] * d->qvel[da[i]];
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
        bodies(plant, d, pb);
        bodies(plant, refd, rb);
        double mg = 0, ml = 0;
        for (int b = 0; b < 23; ++b) {
          double eg = 0, el = 0;
          for (int r = 0; r < 3; ++r) {
            eg += std::pow(pb[3 * b + r] - rb[3 * b + r], 2);
            el += std::pow((pb[3 * b + r] - pb[r]) - (rb[3 * b + r] - rb[r]), 2);
          }
          mg += std::sqrt(eg) / 23;
          ml += std::sqrt(el) / 23;
        }
        sum_g += mg; sum_l += ml; ++frames;
        max_mean = std::fmax(max_mean, mg);
        if (mg > 0.5 || d->qpos[2] < 0.5) { ok = false; fell_at = d->time; }
      }
      std::printf("%-14s %s  frames %5ld  E_g-mpjpe %6.1f mm  E_mpjpe %6.1f mm  max mean dist %6.1f mm  pelvis z %.3f%s\n",
                  demo_motion_name(mo), ok ? "OK  " : "FAIL", frames, 1000 * sum_g / frames, 1000 * sum_l / frames,
                  1000 * max_mean, d->qpos[2], ok ? "" : (" fell at " + std::to_string(fell_at)).c_str());
    }
    mj_deleteData(refd);
    mj_deleteData(d);
    mj_deleteModel(plant);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hdc-oracle-probe: %s\n", e.what());
    return 1;
  }
  mj_deleteModel(m);
  return 0;
}
