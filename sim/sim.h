// sim.h — the MuJoCo adapter: the H1 in MuJoCo as a robot that takes joint-position targets.
//
// SimModel is the immutable part (the loaded scene, joint/body maps, nominal gains), shared
// read-only across threads; Sim is one robot's mutable world (its own randomized copy of the
// model, mjData, latency queue, noise streams). Per control tick the policy sets the targets;
// Sim::step() then runs `decimation` sim steps, each applying the PD law
//   τ = kp (a − q) − kd q̇  (+ torque noise)  clipped to ± the effort limit
// on the target `a` commanded latency_steps sim steps earlier.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <mujoco/mujoco.h>

#include "domain_randomization.h"
#include "hdc/action_buffer.h"
#include "obs_noise.h"
#include "hdc/rng.h"
#include "hdc/motion.h"
#include "hdc/robot.h"
#include "hdc/robot_state.h"

namespace hdc::sim {

// What the adapter needs to know about the robot beyond the MJCF.
struct RobotConfig {
  struct Extended {  // a virtual body rigidly attached to a real one (hands, head)
    std::string name, parent;
    Eigen::Vector3d offset;  // in the parent's frame
  };
  std::vector<std::string> joint_names;  // hinge joints in policy (URDF) order
  std::vector<std::string> body_names;   // the full body set: real bodies and extended names
  std::vector<Extended> extended;
  std::string root_body;
  std::string imu_body;
  Eigen::VectorXd kp, kd, effort;  // nominal PD gains and effort limits, per joint
  Eigen::VectorXd home_q;          // home pose, per joint (the oracle's linearization point)
  Eigen::Vector3d home_root_pos = Eigen::Vector3d::Zero();  // root position at home
  Eigen::Quaterniond home_root_quat = Eigen::Quaterniond::Identity();
  // The feet (the spec's "feet"): foot bodies and the sole centre in each foot's frame. Empty
  // names when the spec has no feet: the oracle refuses such a robot.
  std::string left_foot, right_foot;
  Eigen::Vector3d sole_offset = Eigen::Vector3d::Zero();

  // From a robot spec: joints, gains, limits and home pose, the full body set and its extended
  // bodies, the feet. The only way the robot's facts reach the simulator and the oracle.
  static RobotConfig from_spec(const RobotSpec& spec);
  void validate() const;  // throws hdc::Error(InvalidArgument/Shape)
};

// Paths of the H1 scene and robot spec that ship in robots/h1/, as hdc::data_path finds them
// ($HDC_DATA_DIR, the installed share/hdc, the source tree); throws hdc::Error(IO) if none has them.
std::string default_scene_path();
std::string default_spec_path();

// The seed of an independent random stream per (seed, episode, purpose): the Sim's streams are
// purposes 0 (DR sample), 1 (per-step noise), 2 (observation noise); collection's action noise is 3.
uint64_t stream_seed(uint64_t seed, uint64_t episode, uint64_t purpose);

class SimModel {
 public:
  // Loads the MJCF scene; throws hdc::Error(IO/Format) naming the file, or naming the joint
  // or body of the RobotConfig that the scene lacks. Terrain::Rough adds a heightfield floor.
  SimModel(const std::string& scene_path, RobotConfig robot, Terrain terrain = Terrain::Flat);
  ~SimModel();
  SimModel(const SimModel&) = delete;
  SimModel& operator=(const SimModel&) = delete;

  const mjModel* model() const noexcept { return model_; }
  const RobotConfig& robot() const noexcept { return robot_; }
  const std::string& path() const noexcept { return path_; }
  int num_joints() const noexcept { return static_cast<int>(robot_.joint_names.size()); }
  int num_bodies() const noexcept { return static_cast<int>(robot_.body_names.size()); }
  Terrain terrain() const noexcept { return terrain_; }

  // Index maps into the MuJoCo model.
  int root_qpos_adr() const noexcept { return root_qpos_; }
  int root_dof_adr() const noexcept { return root_dof_; }
  int root_body_id() const noexcept { return root_body_; }
  int imu_body_id() const noexcept { return imu_body_; }
  const std::vector<int>& joint_qpos_adr() const noexcept { return jnt_qpos_; }
  const std::vector<int>& joint_dof_adr() const noexcept { return jnt_dof_; }
  const std::vector<int>& joint_actuator() const noexcept { return jnt_act_; }  // −1: qfrc_applied
  // Per full-set body: the MuJoCo body id it is attached to, and the offset in that body.
  const std::vector<int>& body_parent_id() const noexcept { return body_parent_; }
  const std::vector<Eigen::Vector3d>& body_offset() const noexcept { return body_offset_; }
  // The robot's own bodies (everything below the root, the root included): DR mass targets.
  const std::vector<int>& robot_body_ids() const noexcept { return robot_bodies_; }
  int terrain_hfield() const noexcept { return hfield_; }

 private:
  std::string path_;
  RobotConfig robot_;
  Terrain terrain_;
  mjModel* model_ = nullptr;
  int root_qpos_ = -1, root_dof_ = -1, root_body_ = -1, imu_body_ = -1, hfield_ = -1;
  std::vector<int> jnt_qpos_, jnt_dof_, jnt_act_, body_parent_, robot_bodies_;
  std::vector<Eigen::Vector3d> body_offset_;
};

struct SimOptions {
  static constexpr double kDt = 0.005;  // the sim step the scene must declare
  int decimation = 4;                   // sim steps per control tick (50 Hz)
  DrRanges dr = DrRanges::none();
  double obs_noise_level = 0;           // > 0: policies add observation noise at this level (dr_noise: 1)
  ObservationNoiseScales obs_noise_scales;  // its per-term scales (docs/robot.md "Observation noise"; hdc-eval --obs-noise-terms)
  // What a model with the latency term is told (hdc-eval --policy-latency-ms); < 0: each
  // episode's true latency (DrSample::latency_s), as the oracle is told.
  double policy_latency_s = -1;
  // How a model's controller samples (--sampling); empty: the model's inference.sampling.
  std::optional<hdc::Sampling> policy_sampling;
  // Whether the oracle conditions the raw reference before following it (--oracle-reference;
  // reference_conditioner.h); false: it follows the raw reference exactly.
  bool oracle_conditioning = true;
  uint64_t seed = 0;

  // The settings of the tools' --env for evaluation (latency U(30, 90) ms, no pushes).
  static SimOptions for_env(Env env, uint64_t seed);
};

class Sim {
 public:
  Sim(std::shared_ptr<const SimModel> model, const SimOptions& options);
  ~Sim();
  Sim(const Sim&) = delete;
  Sim& operator=(const Sim&) = delete;

  // Starts an episode: draws a new DR sample (episode `episode` of this seed), applies it to
  // this robot's model copy, places the robot and holds targets at q. qd may be empty (zero).
  void reset(const Eigen::Vector3d& root_pos, const Eigen::Quaterniond& root_quat, const Eigen::VectorXd& q,
             const Eigen::VectorXd& qd = Eigen::VectorXd(), uint64_t episode = 0);

  // Starts an episode of a reference motion whose first frame is f0 (what hdc-track, hdc-eval
  // and hdc-collect do): at f0 when the robot can stand in it — joints inside their limits, each
  // foot within 2 cm of its home height and 0.05 rad of its home tilt, the feet as far apart as
  // at home within 1 cm —, else at rest in the home pose under f0's pelvis
  // (x, y and heading): retargeted clips often start with a foot in the air or in the floor, a
  // pose no robot starts from. Returns true when it started at f0.
  bool reset_to_reference(const MotionSample& f0, uint64_t episode = 0);

  // The joint-position targets for the next control period (policy output). No allocation.
  void set_targets(const Eigen::Ref<const Eigen::VectorXd>& targets);
  // One control period: decimation sim steps of PD, then the state is refreshed. No allocation.
  void step();

  const RobotState& state() const noexcept { return state_; }
  // Full-set body positions (3 × num_bodies, world frame) at the current state.
  const Eigen::Matrix3Xd& body_positions() const noexcept { return bodies_; }
  double time() const noexcept { return data_->time; }
  int tick() const noexcept { return tick_; }
  double control_dt() const noexcept { return SimOptions::kDt * options_.decimation; }

  const SimModel& sim_model() const noexcept { return *base_; }
  const mjModel* model() const noexcept { return model_; }  // this robot's randomized copy
  const mjData* data() const noexcept { return data_; }
  mjData* data() noexcept { return data_; }
  const SimOptions& options() const noexcept { return options_; }
  const DrSample& dr() const noexcept { return dr_; }
  // Effective (randomized) gains of this episode.
  const Eigen::VectorXd& kp() const noexcept { return kp_; }
  const Eigen::VectorXd& kd() const noexcept { return kd_; }
  const Eigen::VectorXd& effort() const noexcept { return base_->robot().effort; }
  // The torques applied in the last sim step, and the target that produced them.
  const Eigen::VectorXd& last_torque() const noexcept { return tau_; }
  const Eigen::VectorXd& applied_target() const noexcept { return applied_; }
  // A noise stream for observation noise (dr_noise), seeded from the options and episode.
  Rng& obs_noise_rng() noexcept { return obs_rng_; }

  // Recomputes state() and body_positions() from mjData (after external edits to mjData).
  void refresh();

 private:
  void apply_dr();
  void fill_terrain();
  void sim_step();

  std::shared_ptr<const SimModel> base_;
  SimOptions options_;
  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
  DrSample dr_;
  Rng dr_rng_, step_rng_, obs_rng_;
  Eigen::VectorXd kp_, kd_, tau_, applied_, commanded_;
  Eigen::MatrixXd queue_;  // num_joints × (max latency + 1), ring of commanded targets per sim step
  int queue_head_ = 0;
  long step_count_ = 0;
  int tick_ = 0;
  double next_push_ = 0.0;
  RobotState state_;
  Eigen::Matrix3Xd bodies_;
};

}  // namespace hdc::sim
