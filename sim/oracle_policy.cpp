// oracle_policy.cpp — see oracle_policy.h.
#include "oracle_policy.h"

#include "hdc/error.h"

namespace hdc::sim {

OracleConfig oracle_config_for(const RobotConfig& r) {
  if (r.left_foot.empty() || r.right_foot.empty())
    throw Error(Status::InvalidArgument,
                "the oracle needs the robot's feet: the robot spec has no \"feet\" section (feet.left, feet.right, "
                "feet.sole_offset)");
  OracleConfig c;
  c.joint_names = r.joint_names;
  c.kp = r.kp;
  c.kd = r.kd;
  c.root_body = r.root_body;
  c.left_foot = r.left_foot;
  c.right_foot = r.right_foot;
  c.sole_offset = r.sole_offset;
  c.home_q = r.home_q;
  c.imu_body = r.imu_body;
  c.home_height = r.home_root_pos.z();
  c.decimation = SimOptions{}.decimation;
  return c;
}

OraclePolicy::OraclePolicy(std::shared_ptr<const SimModel> sim_model, const ReferenceMotion& shape_of,
                           const OracleConfig& config)
    : sim_model_(std::move(sim_model)),
      oracle_(sim_model_->model(), config),
      conditioner_(shape_of.model().spec(), sim_model_->model(), config.conditioner),
      sample_(shape_of.make_sample()),
      reading_(static_cast<int>(config.joint_names.size())) {}

Status OraclePolicy::reset(const RobotState&) {
  if (!bound()) return Status::State;
  Sim& s = sim();
  if (s.options().decimation != oracle_.config().decimation) return Status::InvalidArgument;
  if (s.dr().latency_steps > oracle_.config().max_latency_steps) return Status::InvalidArgument;
  oracle_.reset(s.data(), s.dr().latency_steps);
  try {
    tracked_ = oracle_.config().condition_reference ? &conditioner_.condition(ref(), s.data()) : &ref();
  } catch (const Error& e) {
    return e.status();
  } catch (const std::exception&) {
    return Status::Internal;
  }
  return Status::Ok;
}

Status OraclePolicy::act(const RobotState& state, double, Eigen::Ref<Eigen::VectorXd> targets) {
  if (!bound() || !tracked_) return Status::State;
  if (targets.size() != oracle_.num_joints()) return Status::Shape;
  Sim& s = sim();
  tracked_->sample(s.time() + oracle_.lookahead(), sample_);
  if (!oracle_.config().sensing) return oracle_.act(s.model(), s.data(), sample_, targets.data());
  // What the robot senses: the true readings with the episode's sensor noise.
  if (state.q.size() != reading_.q.size() || state.qd.size() != reading_.qd.size()) return Status::Shape;
  reading_.read(state);
  SensorNoise{s.options().obs_noise_scales, s.options().obs_noise_level}.apply(reading_, s.obs_noise_rng());
  return oracle_.act(reading_, sample_, targets.data());
}

}  // namespace hdc::sim
