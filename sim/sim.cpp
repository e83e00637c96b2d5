#include "sim.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "hdc/data_path.h"
#include "hdc/error.h"
#include "hdc/input_file.h"

namespace hdc::sim {

// ---------------------------------------------------------------- RobotConfig

RobotConfig RobotConfig::from_spec(const RobotSpec& spec) {
  RobotConfig r;
  const int nj = spec.num_joints();
  for (const auto& j : spec.joints) r.joint_names.push_back(j.name);
  r.body_names = spec.full;
  for (const auto& e : spec.extended_bodies) r.extended.push_back({e.name, e.parent, e.offset});
  r.root_body = spec.root_body;
  r.imu_body = spec.imu_body;
  r.kp = spec.kp();
  r.kd = spec.kd();
  r.effort = spec.effort_limit();
  r.home_q = spec.home_q();
  r.home_root_pos = spec.home_root_pos;
  r.home_root_quat = spec.home_root_quat;
  if (spec.has_feet) {
    r.left_foot = spec.feet.left;
    r.right_foot = spec.feet.right;
    r.sole_offset = spec.feet.sole_offset;
  }
  if (r.kp.size() != nj) throw Error(Status::Shape, "robot spec " + spec.source + ": gains do not match the joints");
  return r;
}

void RobotConfig::validate() const {
  const auto nj = static_cast<Eigen::Index>(joint_names.size());
  if (nj == 0) throw Error(Status::InvalidArgument, "robot config: no joints");
  if (kp.size() != nj || kd.size() != nj || effort.size() != nj || home_q.size() != nj)
    throw Error(Status::Shape, "robot config: kp/kd/effort/home_q need " + std::to_string(nj) + " values");
  for (Eigen::Index j = 0; j < nj; ++j)
    if (!(kp[j] >= 0 && kd[j] >= 0 && effort[j] > 0 && std::isfinite(kp[j] + kd[j] + effort[j])))
      throw Error(Status::InvalidArgument, "robot config: bad gain or effort limit for " + joint_names[j]);
  if (body_names.empty()) throw Error(Status::InvalidArgument, "robot config: no bodies");
  if (root_body.empty() || imu_body.empty()) throw Error(Status::InvalidArgument, "robot config: no root or IMU body");
}

std::string default_scene_path() { return data_path("robots/h1/h1.xml"); }
std::string default_spec_path() { return data_path("robots/h1/h1.json"); }

// ---------------------------------------------------------------- SimModel

namespace {

std::string dir_of(const std::string& path) {
  const auto p = path.find_last_of('/');
  return p == std::string::npos ? std::string(".") : path.substr(0, p);
}
std::string base_of(const std::string& path) {
  const auto p = path.find_last_of('/');
  return p == std::string::npos ? path : path.substr(p + 1);
}

// Rough terrain: a wrapper scene, held in a MuJoCo VFS next to the real file so that its
// relative includes/meshes resolve, that includes the scene and adds a heightfield floor
// (elevations are drawn per episode by Sim).
mjModel* load_scene(const std::string& path, Terrain terrain, std::string& error) {
  char err[1024] = "";
  if (terrain == Terrain::Flat) {
    mjModel* m = mj_loadXML(path.c_str(), nullptr, err, sizeof err);
    error = err;
    return m;
  }
  const std::string wrapper_name = "hdc_rough_terrain_scene.xml";
  const std::string xml =
      "<mujoco><include file=\"" + base_of(path) +
      "\"/><asset><hfield name=\"hdc_terrain\" nrow=\"81\" ncol=\"81\" size=\"4 4 1 0.1\"/></asset>"
      "<worldbody><geom name=\"hdc_terrain\" type=\"hfield\" hfield=\"hdc_terrain\" rgba=\"0.5 0.55 0.5 1\"/>"
      "</worldbody></mujoco>";
  mjVFS vfs;
  mj_defaultVFS(&vfs);
  mj_makeEmptyFileVFS(&vfs, wrapper_name.c_str(), static_cast<int>(xml.size()));
  const int i = mj_findFileVFS(&vfs, wrapper_name.c_str());
  std::memcpy(vfs.filedata[i], xml.data(), xml.size());
  mjModel* m = mj_loadXML((dir_of(path) + "/" + wrapper_name).c_str(), &vfs, err, sizeof err);
  mj_deleteVFS(&vfs);
  error = err;
  return m;
}

}  // namespace

SimModel::SimModel(const std::string& scene_path, RobotConfig robot, Terrain terrain)
    : path_(scene_path), robot_(std::move(robot)), terrain_(terrain) {
  robot_.validate();
  // A regular file of bounded size before MuJoCo opens it: a FIFO would block mj_loadXML, /dev/zero
  // would be read without end, a directory would give a parser error.
  (void)check_input_file(scene_path, "MuJoCo scene", kMaxSceneFileBytes);
  std::string error;
  model_ = load_scene(scene_path, terrain, error);
  if (!model_) throw Error(Status::Format, "MuJoCo scene '" + scene_path + "': " + error);
  try {
    // The adapter's rates are fixed by design.md (dt 0.005, PD each step).
    model_->opt.timestep = SimOptions::kDt;
    const auto need = [&](mjtObj type, const std::string& name, const char* what) {
      const int id = mj_name2id(model_, type, name.c_str());
      if (id < 0) throw Error(Status::Format, "MuJoCo scene '" + scene_path + "' has no " + what + " '" + name + "'");
      return id;
    };
    root_body_ = need(mjOBJ_BODY, robot_.root_body, "body");
    imu_body_ = need(mjOBJ_BODY, robot_.imu_body, "body");
    for (const std::string* foot : {&robot_.left_foot, &robot_.right_foot})
      if (!foot->empty()) need(mjOBJ_BODY, *foot, "foot body");
    const int rj = model_->body_jntadr[root_body_];
    if (rj < 0 || model_->jnt_type[rj] != mjJNT_FREE)
      throw Error(Status::Format, "MuJoCo scene '" + scene_path + "': root body '" + robot_.root_body +
                                      "' has no free joint");
    root_qpos_ = model_->jnt_qposadr[rj];
    root_dof_ = model_->jnt_dofadr[rj];
    for (const auto& name : robot_.joint_names) {
      const int j = need(mjOBJ_JOINT, name, "joint");
      if (model_->jnt_type[j] != mjJNT_HINGE)
        throw Error(Status::Format, "MuJoCo scene '" + scene_path + "': joint '" + name + "' is not a hinge");
      jnt_qpos_.push_back(model_->jnt_qposadr[j]);
      jnt_dof_.push_back(model_->jnt_dofadr[j]);
      int act = -1;
      for (int a = 0; a < model_->nu; ++a) {
        if (model_->actuator_trntype[a] != mjTRN_JOINT || model_->actuator_trnid[2 * a] != j) continue;
        // The PD runs here, so a joint actuator must be a plain motor (force = gear · ctrl).
        const bool motor = model_->actuator_gaintype[a] == mjGAIN_FIXED && model_->actuator_gainprm[a * mjNGAIN] == 1 &&
                           model_->actuator_biastype[a] == mjBIAS_NONE && model_->actuator_dyntype[a] == mjDYN_NONE &&
                           model_->actuator_gear[6 * a] != 0;
        if (!motor)
          throw Error(Status::Format, "MuJoCo scene '" + scene_path + "': actuator on joint '" + name +
                                          "' is not a motor (the adapter applies PD torques itself)");
        act = a;
      }
      jnt_act_.push_back(act);
    }
    for (const auto& name : robot_.body_names) {
      const int b = mj_name2id(model_, mjOBJ_BODY, name.c_str());
      if (b >= 0) {
        body_parent_.push_back(b);
        body_offset_.push_back(Eigen::Vector3d::Zero());
        continue;
      }
      const auto ext = std::find_if(robot_.extended.begin(), robot_.extended.end(),
                                    [&](const RobotConfig::Extended& e) { return e.name == name; });
      if (ext == robot_.extended.end())
        throw Error(Status::Format, "MuJoCo scene '" + scene_path + "' has no body '" + name +
                                        "' (and it is not an extended body)");
      body_parent_.push_back(need(mjOBJ_BODY, ext->parent, "body"));
      body_offset_.push_back(ext->offset);
    }
    for (int b = 1; b < model_->nbody; ++b)
      if (model_->body_rootid[b] == model_->body_rootid[root_body_]) robot_bodies_.push_back(b);
    if (terrain_ == Terrain::Rough) hfield_ = mj_name2id(model_, mjOBJ_HFIELD, "hdc_terrain");
  } catch (...) {
    mj_deleteModel(model_);
    throw;
  }
}

SimModel::~SimModel() { mj_deleteModel(model_); }

// ---------------------------------------------------------------- Sim

SimOptions SimOptions::for_env(Env env, uint64_t seed) {
  SimOptions o;
  o.seed = seed;
  o.dr = env == Env::Clean ? DrRanges::none() : DrRanges::eval();
  o.obs_noise_level = env == Env::DrNoise ? 1.0 : 0.0;
  return o;
}

uint64_t stream_seed(uint64_t seed, uint64_t episode, uint64_t purpose) {
  uint64_t z = seed + 0x9E3779B97F4A7C15ull * (episode + 1) + 0xD1B54A32D192ED03ull * (purpose + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

Sim::Sim(std::shared_ptr<const SimModel> model, const SimOptions& options)
    : base_(std::move(model)), options_(options), state_(base_ ? base_->num_joints() : 0) {
  if (!base_) throw Error(Status::InvalidArgument, "Sim: null SimModel");
  if (options_.decimation < 1) throw Error(Status::InvalidArgument, "Sim: decimation must be >= 1");
  options_.dr.validate();
  if (options_.dr.terrain == Terrain::Rough && base_->terrain_hfield() < 0)
    throw Error(Status::InvalidArgument, "Sim: rough terrain needs a SimModel built with Terrain::Rough");
  model_ = mj_copyModel(nullptr, base_->model());
  data_ = mj_makeData(model_);
  if (!model_ || !data_) throw Error(Status::Internal, "Sim: MuJoCo could not allocate the model/data");
  const int nj = base_->num_joints();
  kp_ = base_->robot().kp;
  kd_ = base_->robot().kd;
  tau_ = Eigen::VectorXd::Zero(nj);
  applied_ = Eigen::VectorXd::Zero(nj);
  commanded_ = Eigen::VectorXd::Zero(nj);
  const int max_latency =
      options_.dr.enabled ? static_cast<int>(std::ceil(options_.dr.latency_hi_s / SimOptions::kDt)) + 1 : 0;
  queue_ = Eigen::MatrixXd::Zero(nj, max_latency + 1);
  bodies_ = Eigen::Matrix3Xd::Zero(3, base_->num_bodies());
  dr_ = DrSample::nominal(static_cast<int>(base_->robot_body_ids().size()), nj);
  Eigen::VectorXd q0 = Eigen::VectorXd::Zero(nj);
  reset(Eigen::Vector3d(0, 0, 1), Eigen::Quaterniond::Identity(), q0);
}

Sim::~Sim() {
  mj_deleteData(data_);
  mj_deleteModel(model_);
}

void Sim::apply_dr() {
  mj_copyModel(model_, base_->model());  // back to nominal, then randomize
  mjModel* m = model_;
  for (int g = 0; g < m->ngeom; ++g) m->geom_friction[3 * g] *= dr_.friction_scale;
  const int root = base_->root_body_id();
  for (int i = 0; i < 3; ++i) m->body_ipos[3 * root + i] += dr_.com_offset[i];
  const auto& bodies = base_->robot_body_ids();
  for (size_t i = 0; i < bodies.size(); ++i) {
    m->body_mass[bodies[i]] *= dr_.mass_scale[static_cast<Eigen::Index>(i)];
    for (int k = 0; k < 3; ++k) m->body_inertia[3 * bodies[i] + k] *= dr_.mass_scale[static_cast<Eigen::Index>(i)];
  }
  kp_ = base_->robot().kp.cwiseProduct(dr_.kp_scale);
  kd_ = base_->robot().kd.cwiseProduct(dr_.kd_scale);
  if (base_->terrain_hfield() >= 0) fill_terrain();
  mj_setConst(model_, data_);  // subtree masses etc. follow the new masses
}

void Sim::fill_terrain() {
  // Smooth random bumps (sum of a few random cosines), 0 … rough_height above the floor; a
  // rough-terrain model run with flat settings keeps the heightfield at 0.
  const mjModel* b = base_->model();
  const int h = base_->terrain_hfield();
  const int nr = b->hfield_nrow[h], nc = b->hfield_ncol[h], adr = b->hfield_adr[h];
  const double height = options_.dr.terrain == Terrain::Rough ? options_.dr.rough_height : 0.0;
  double ax[4], ay[4], ph[4];
  for (int k = 0; k < 4; ++k) {
    ax[k] = dr_rng_.uniform(2.0, 12.0);
    ay[k] = dr_rng_.uniform(2.0, 12.0);
    ph[k] = dr_rng_.uniform(0.0, 2 * M_PI);
  }
  // hfield size z scales the [0, 1] data: size="4 4 1 0.1" → elevation = data [m].
  for (int r = 0; r < nr; ++r)
    for (int c = 0; c < nc; ++c) {
      const double x = static_cast<double>(c) / (nc - 1), y = static_cast<double>(r) / (nr - 1);
      double v = 0;
      for (int k = 0; k < 4; ++k) v += 0.125 * (1 + std::cos(ax[k] * x * 2 * M_PI + ay[k] * y * 2 * M_PI + ph[k]));
      model_->hfield_data[adr + r * nc + c] = static_cast<float>(height * v);
    }
}

void Sim::reset(const Eigen::Vector3d& root_pos, const Eigen::Quaterniond& root_quat, const Eigen::VectorXd& q,
                const Eigen::VectorXd& qd, uint64_t episode) {
  const int nj = base_->num_joints();
  if (q.size() != nj) throw Error(Status::Shape, "Sim::reset: q has " + std::to_string(q.size()) + " values, need " + std::to_string(nj));
  if (qd.size() != 0 && qd.size() != nj)
    throw Error(Status::Shape, "Sim::reset: qd has " + std::to_string(qd.size()) + " values, need " + std::to_string(nj));
  if (!root_pos.allFinite() || !q.allFinite() || !root_quat.coeffs().allFinite() || (qd.size() && !qd.allFinite()))
    throw Error(Status::NonFinite, "Sim::reset: non-finite initial state");
  dr_rng_.reseed(stream_seed(options_.seed, episode, 0));
  step_rng_.reseed(stream_seed(options_.seed, episode, 1));
  obs_rng_.reseed(stream_seed(options_.seed, episode, 2));
  dr_ = sample_dr(options_.dr, static_cast<int>(base_->robot_body_ids().size()), nj, SimOptions::kDt, dr_rng_);
  apply_dr();

  mj_resetData(model_, data_);
  const Eigen::Quaterniond rq = root_quat.normalized();
  double* qpos = data_->qpos + base_->root_qpos_adr();
  for (int i = 0; i < 3; ++i) qpos[i] = root_pos[i];
  qpos[3] = rq.w(), qpos[4] = rq.x(), qpos[5] = rq.y(), qpos[6] = rq.z();
  // Rough terrain: start above the highest bump, the robot settles in the first ticks.
  if (options_.dr.terrain == Terrain::Rough) qpos[2] += options_.dr.rough_height;
  for (int j = 0; j < nj; ++j) {
    data_->qpos[base_->joint_qpos_adr()[j]] = q[j];
    data_->qvel[base_->joint_dof_adr()[j]] = qd.size() ? qd[j] : 0.0;
  }
  commanded_ = q;
  applied_ = q;
  queue_.colwise() = q;
  queue_head_ = 0;
  step_count_ = 0;
  tick_ = 0;
  tau_.setZero();
  next_push_ = dr_.push_interval_s > 0 ? dr_.push_interval_s : -1.0;
  mj_forward(model_, data_);
  refresh();
}

bool Sim::reset_to_reference(const MotionSample& f0, uint64_t episode) {
  const RobotConfig& rc = base_->robot();
  const mjModel* m = base_->model();
  const int nj = base_->num_joints();
  if (f0.q.size() != nj) throw Error(Status::Shape, "Sim::reset_to_reference: the frame has " + std::to_string(f0.q.size()) + " joints, need " + std::to_string(nj));
  const int feet[2] = {mj_name2id(m, mjOBJ_BODY, rc.left_foot.c_str()), mj_name2id(m, mjOBJ_BODY, rc.right_foot.c_str())};
  bool standable = feet[0] >= 0 && feet[1] >= 0 && f0.root_pos.allFinite() && f0.q.allFinite();
  for (int j = 0; j < nj && standable; ++j) {  // inside the joint limits of the scene
    const int id = mj_name2id(m, mjOBJ_JOINT, rc.joint_names[static_cast<std::size_t>(j)].c_str());
    if (id >= 0 && m->jnt_limited[id] && (f0.q[j] < m->jnt_range[2 * id] || f0.q[j] > m->jnt_range[2 * id + 1]))
      standable = false;
  }
  if (standable) {
    // The feet of a pose by kinematics on this robot's data (reset() below overwrites it).
    auto place = [&](const Eigen::Vector3d& p, const Eigen::Quaterniond& quat, const Eigen::VectorXd& q,
                     Eigen::Vector3d foot_pos[2], Eigen::Vector3d foot_z[2]) {
      double* qpos = data_->qpos + base_->root_qpos_adr();
      const Eigen::Quaterniond rq = quat.normalized();
      for (int i = 0; i < 3; ++i) qpos[i] = p[i];
      qpos[3] = rq.w(), qpos[4] = rq.x(), qpos[5] = rq.y(), qpos[6] = rq.z();
      for (int j = 0; j < nj; ++j) data_->qpos[base_->joint_qpos_adr()[j]] = q[j];
      mj_kinematics(m, data_);
      for (int f = 0; f < 2; ++f) {
        foot_pos[f] = Eigen::Map<const Eigen::Vector3d>(data_->xpos + 3 * feet[f]);
        foot_z[f] = Eigen::Vector3d(data_->xmat[9 * feet[f] + 2], data_->xmat[9 * feet[f] + 5], data_->xmat[9 * feet[f] + 8]);
      }
    };
    Eigen::Vector3d hp[2], hz[2], fp[2], fz[2];
    place(rc.home_root_pos, rc.home_root_quat, rc.home_q, hp, hz);
    place(f0.root_pos, f0.root_quat, f0.q, fp, fz);
    for (int f = 0; f < 2; ++f)
      if (std::abs(fp[f].z() - hp[f].z()) > 0.02 || std::acos(std::min(1.0, fz[f].dot(hz[f]))) > 0.05) standable = false;
    // Without ankle roll two flat feet only fit the home width.
    if (std::abs((fp[0] - fp[1]).head<2>().norm() - (hp[0] - hp[1]).head<2>().norm()) > 0.01) standable = false;
  }
  if (standable) {
    reset(f0.root_pos, f0.root_quat, f0.q, f0.qd, episode);
    return true;
  }
  const Eigen::Matrix3d R = f0.root_quat.normalized().toRotationMatrix();
  const Eigen::Quaterniond heading(Eigen::AngleAxisd(std::atan2(R(1, 0), R(0, 0)), Eigen::Vector3d::UnitZ()));
  const Eigen::Vector3d pos(f0.root_pos.x(), f0.root_pos.y(), rc.home_root_pos.z());
  reset(pos, heading * rc.home_root_quat, rc.home_q, Eigen::VectorXd(), episode);
  return false;
}

void Sim::set_targets(const Eigen::Ref<const Eigen::VectorXd>& targets) {
  if (targets.size() != commanded_.size())
    throw Error(Status::Shape, "Sim::set_targets: " + std::to_string(targets.size()) + " targets, need " +
                                   std::to_string(commanded_.size()));
  if (!targets.allFinite()) throw Error(Status::NonFinite, "Sim::set_targets: non-finite joint target");
  commanded_ = targets;
}

void Sim::sim_step() {
  // Latency queue: record this step's command, apply the one from latency_steps steps ago.
  const int cap = static_cast<int>(queue_.cols());
  const int lat = std::min(dr_.latency_steps, cap - 1);
  queue_.col(queue_head_) = commanded_;
  applied_ = queue_.col((queue_head_ - lat + cap) % cap);
  queue_head_ = (queue_head_ + 1) % cap;

  const auto& effort = base_->robot().effort;
  const auto& qadr = base_->joint_qpos_adr();
  const auto& dadr = base_->joint_dof_adr();
  const auto& act = base_->joint_actuator();
  for (int j = 0; j < static_cast<int>(qadr.size()); ++j) {
    double tau = kp_[j] * (applied_[j] - data_->qpos[qadr[j]]) - kd_[j] * data_->qvel[dadr[j]];
    if (dr_.torque_noise > 0) tau += dr_.torque_noise * effort[j] * step_rng_.uniform(-1.0, 1.0);
    tau = std::clamp(tau, -effort[j], effort[j]);
    tau_[j] = tau;
    if (act[j] >= 0)
      data_->ctrl[act[j]] = tau / model_->actuator_gear[6 * act[j]];
    else
      data_->qfrc_applied[dadr[j]] = tau;
  }
  mj_step(model_, data_);
  ++step_count_;
}

void Sim::step() {
  for (int i = 0; i < options_.decimation; ++i) sim_step();
  ++tick_;
  if (next_push_ > 0 && data_->time >= next_push_ - 1e-9) {
    // A push: a random horizontal velocity change of the root (data collection only).
    for (int i = 0; i < 2; ++i) data_->qvel[base_->root_dof_adr() + i] += step_rng_.uniform(-dr_.push_max_vel, dr_.push_max_vel);
    next_push_ += dr_.push_interval_s;
  }
  mj_forward(model_, data_);  // positions/velocities of the post-step state
  refresh();
}

void Sim::refresh() {
  const double* qpos = data_->qpos + base_->root_qpos_adr();
  state_.root_pos = Eigen::Vector3d(qpos[0], qpos[1], qpos[2]);
  state_.root_quat = Eigen::Quaterniond(qpos[3], qpos[4], qpos[5], qpos[6]);
  const auto& qadr = base_->joint_qpos_adr();
  const auto& dadr = base_->joint_dof_adr();
  for (size_t j = 0; j < qadr.size(); ++j) {
    state_.q[static_cast<Eigen::Index>(j)] = data_->qpos[qadr[j]];
    state_.qd[static_cast<Eigen::Index>(j)] = data_->qvel[dadr[j]];
  }
  const int imu = base_->imu_body_id();
  const double* iq = data_->xquat + 4 * imu;
  state_.imu_quat = Eigen::Quaterniond(iq[0], iq[1], iq[2], iq[3]);
  mjtNum vel[6];
  mj_objectVelocity(model_, data_, mjOBJ_BODY, imu, vel, 1);  // [angular; linear], local frame
  state_.imu_gyro = Eigen::Vector3d(vel[0], vel[1], vel[2]);
  const auto& parent = base_->body_parent_id();
  const auto& offset = base_->body_offset();
  for (size_t i = 0; i < parent.size(); ++i) {
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(data_->xmat + 9 * parent[i]);
    const Eigen::Map<const Eigen::Vector3d> p(data_->xpos + 3 * parent[i]);
    bodies_.col(static_cast<Eigen::Index>(i)).noalias() = p + R * offset[i];
  }
}

}  // namespace hdc::sim
