// C API: robot (spec + URDF kinematics) and the observation builder.
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "capi_internal.h"
#include "hdc/compat.h"
#include "hdc/kinematics.h"
#include "hdc/observation.h"
#include "hdc_model_internal.h"

struct hdc_robot {
  std::shared_ptr<const hdc::RobotModel> model;
};

struct hdc_obs_builder {
  hdc::ObservationBuilder builder;
  hdc::RobotState state;
  Eigen::Matrix3Xd ref_pos, ref_vel;
};

namespace {

bool body_set(const hdc_body_set& s, hdc::BodySet& out) {  // by reference: see enum_value
  const int v = hdc::capi::enum_value(s);
  if (v != HDC_BODIES_3POINT && v != HDC_BODIES_FULL) return false;
  out = v == HDC_BODIES_3POINT ? hdc::BodySet::ThreePoint : hdc::BodySet::Full;
  return true;
}

bool finite(const double* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

hdc_status create_builder(const char* fn, const hdc_robot* robot, hdc_body_set goal, hdc::ObservationTerms terms,
                          hdc_obs_builder** out) {
  HDC_CHECK_ARG(out, fn, "out is NULL");
  *out = nullptr;
  HDC_CHECK_ARG(robot, fn, "robot is NULL");
  hdc::BodySet s;
  HDC_CHECK_ARG(body_set(goal, s), fn, "goal = " + std::to_string(hdc::capi::enum_value(goal)) + " is not a hdc_body_set");
  return hdc::capi::guarded(fn, [&] {
    const int nb = robot->model->num_bodies(s);
    auto b = std::unique_ptr<hdc_obs_builder>(new hdc_obs_builder{
        hdc::ObservationBuilder(robot->model, s, terms), hdc::RobotState(robot->model->num_joints()),
        Eigen::Matrix3Xd::Zero(3, nb), Eigen::Matrix3Xd::Zero(3, nb)});
    *out = b.release();
    return HDC_OK;
  });
}

}  // namespace

extern "C" {

hdc_status hdc_robot_load(const char* spec_json_path, hdc_robot** out) {
  static const char* fn = "hdc_robot_load";
  HDC_CHECK_ARG(out, fn, "out is NULL");
  *out = nullptr;
  HDC_CHECK_ARG(spec_json_path, fn, "spec_json_path is NULL");
  return hdc::capi::guarded(fn, [&] {
    auto robot = std::make_unique<hdc_robot>();
    robot->model = hdc::RobotModel::load(spec_json_path);
    *out = robot.release();
    return HDC_OK;
  });
}

void hdc_robot_free(hdc_robot* robot) { delete robot; }

int32_t hdc_robot_num_joints(const hdc_robot* robot) { return robot ? robot->model->num_joints() : 0; }

int32_t hdc_robot_num_bodies(const hdc_robot* robot, hdc_body_set set) {
  hdc::BodySet s;
  if (!robot || !body_set(set, s)) return 0;
  return robot->model->num_bodies(s);
}

hdc_status hdc_robot_body_positions(const hdc_robot* robot, hdc_body_set set, const double root_pos[3],
                                    const double root_quat_wxyz[4], const double* q, double* out_xyz) {
  static const char* fn = "hdc_robot_body_positions";
  HDC_CHECK_ARG(robot, fn, "robot is NULL");
  hdc::BodySet s;
  HDC_CHECK_ARG(body_set(set, s), fn, "set = " + std::to_string(hdc::capi::enum_value(set)) + " is not a hdc_body_set");
  HDC_CHECK_ARG(root_pos, fn, "root_pos is NULL");
  HDC_CHECK_ARG(root_quat_wxyz, fn, "root_quat_wxyz is NULL");
  HDC_CHECK_ARG(out_xyz, fn, "out_xyz is NULL");
  const int nj = robot->model->num_joints();
  HDC_CHECK_ARG(q || nj == 0, fn, "q is NULL");
  if (!finite(root_pos, 3) || !finite(root_quat_wxyz, 4) || !finite(q, nj))
    return hdc::capi::fail(HDC_E_NONFINITE, std::string(fn) + ": root_pos, root_quat_wxyz or q holds a NaN/Inf");
  const Eigen::Quaterniond quat(root_quat_wxyz[0], root_quat_wxyz[1], root_quat_wxyz[2], root_quat_wxyz[3]);
  HDC_CHECK_ARG(quat.norm() > 1e-9, fn, "root_quat_wxyz is zero");
  return hdc::capi::guarded(fn, [&] {
    hdc::Kinematics kin(robot->model);
    kin.forward(Eigen::Vector3d(root_pos[0], root_pos[1], root_pos[2]), quat,
                Eigen::Map<const Eigen::VectorXd>(q, nj));
    kin.body_positions(s, out_xyz);
    return HDC_OK;
  });
}

// ---- robot metadata: the spec's values, no allocation on success ----

hdc_status hdc_robot_name(const hdc_robot* robot, const char** out) {
  static const char* fn = "hdc_robot_name";
  HDC_CHECK_ARG(out, fn, "out is NULL");
  *out = nullptr;
  HDC_CHECK_ARG(robot, fn, "robot is NULL");
  *out = robot->model->spec().robot.c_str();
  return HDC_OK;
}

hdc_status hdc_robot_control_dt(const hdc_robot* robot, double* out) {
  static const char* fn = "hdc_robot_control_dt";
  HDC_CHECK_ARG(robot, fn, "robot is NULL");
  HDC_CHECK_ARG(out, fn, "out is NULL");
  *out = robot->model->spec().control_dt;
  return HDC_OK;
}

hdc_status hdc_robot_joint_name(const hdc_robot* robot, int32_t joint, const char** out) {
  static const char* fn = "hdc_robot_joint_name";
  HDC_CHECK_ARG(out, fn, "out is NULL");
  *out = nullptr;
  HDC_CHECK_ARG(robot, fn, "robot is NULL");
  const hdc::RobotSpec& s = robot->model->spec();
  if (joint < 0 || joint >= s.num_joints()) return hdc::capi::index_error(fn, "joint", joint, s.num_joints());
  *out = s.joints[static_cast<size_t>(joint)].name.c_str();
  return HDC_OK;
}

hdc_status hdc_robot_joint_limits(const hdc_robot* robot, double* lower, double* upper, double* velocity,
                                  double* effort) {
  static const char* fn = "hdc_robot_joint_limits";
  HDC_CHECK_ARG(robot, fn, "robot is NULL");
  HDC_CHECK_ARG(lower, fn, "lower is NULL");
  HDC_CHECK_ARG(upper, fn, "upper is NULL");
  HDC_CHECK_ARG(velocity, fn, "velocity is NULL");
  HDC_CHECK_ARG(effort, fn, "effort is NULL");
  const std::vector<hdc::JointSpec>& joints = robot->model->spec().joints;
  for (size_t j = 0; j < joints.size(); ++j) {
    lower[j] = joints[j].lower;
    upper[j] = joints[j].upper;
    velocity[j] = joints[j].velocity;
    effort[j] = joints[j].effort;
  }
  return HDC_OK;
}

hdc_status hdc_robot_joint_gains(const hdc_robot* robot, double* kp, double* kd) {
  static const char* fn = "hdc_robot_joint_gains";
  HDC_CHECK_ARG(robot, fn, "robot is NULL");
  HDC_CHECK_ARG(kp, fn, "kp is NULL");
  HDC_CHECK_ARG(kd, fn, "kd is NULL");
  const std::vector<hdc::JointSpec>& joints = robot->model->spec().joints;
  for (size_t j = 0; j < joints.size(); ++j) {
    kp[j] = joints[j].kp;
    kd[j] = joints[j].kd;
  }
  return HDC_OK;
}

hdc_status hdc_robot_home_pose(const hdc_robot* robot, double root_pos[3], double root_quat_wxyz[4], double* q) {
  static const char* fn = "hdc_robot_home_pose";
  HDC_CHECK_ARG(robot, fn, "robot is NULL");
  HDC_CHECK_ARG(root_pos, fn, "root_pos is NULL");
  HDC_CHECK_ARG(root_quat_wxyz, fn, "root_quat_wxyz is NULL");
  const hdc::RobotSpec& s = robot->model->spec();
  HDC_CHECK_ARG(q || s.num_joints() == 0, fn, "q is NULL");
  for (int k = 0; k < 3; ++k) root_pos[k] = s.home_root_pos[k];
  root_quat_wxyz[0] = s.home_root_quat.w();
  root_quat_wxyz[1] = s.home_root_quat.x();
  root_quat_wxyz[2] = s.home_root_quat.y();
  root_quat_wxyz[3] = s.home_root_quat.z();
  for (size_t j = 0; j < s.joints.size(); ++j) q[j] = s.joints[j].home;
  return HDC_OK;
}

hdc_status hdc_robot_body_name(const hdc_robot* robot, hdc_body_set set, int32_t body, const char** out) {
  static const char* fn = "hdc_robot_body_name";
  HDC_CHECK_ARG(out, fn, "out is NULL");
  *out = nullptr;
  HDC_CHECK_ARG(robot, fn, "robot is NULL");
  hdc::BodySet s;
  HDC_CHECK_ARG(body_set(set, s), fn, "set = " + std::to_string(hdc::capi::enum_value(set)) + " is not a hdc_body_set");
  const std::vector<std::string>& names = robot->model->spec().bodies(s);
  const int n = static_cast<int>(names.size());
  if (body < 0 || body >= n) return hdc::capi::index_error(fn, "body", body, n, hdc::body_set_name(s));
  *out = names[static_cast<size_t>(body)].c_str();
  return HDC_OK;
}

hdc_status hdc_robot_imu_body(const hdc_robot* robot, const char** out) {
  static const char* fn = "hdc_robot_imu_body";
  HDC_CHECK_ARG(out, fn, "out is NULL");
  *out = nullptr;
  HDC_CHECK_ARG(robot, fn, "robot is NULL");
  *out = robot->model->spec().imu_body.c_str();
  return HDC_OK;
}


hdc_status hdc_obs_builder_create(const hdc_robot* robot, hdc_body_set goal, hdc_obs_builder** out) {
  return create_builder("hdc_obs_builder_create", robot, goal, {}, out);
}

hdc_status hdc_obs_builder_create_for_model(const hdc_robot* robot, const hdc_model* model, hdc_obs_builder** out) {
  static const char* fn = "hdc_obs_builder_create_for_model";
  HDC_CHECK_ARG(out, fn, "out is NULL");
  *out = nullptr;
  HDC_CHECK_ARG(model, fn, "model is NULL");
  HDC_CHECK_ARG(robot, fn, "robot is NULL");
  // The core's model↔robot check (hdc/compat.h): robot, control rate, joints, body set, IMU
  // body, obs_dim and action_dim; it names the file and the first mismatching field.
  hdc::ModelObservation mo;
  const hdc_status st = hdc::capi::guarded(fn, [&] {
    mo = hdc::check_model_observation(*model->model, model->source, robot->model->spec());
    return HDC_OK;
  });
  if (st != HDC_OK) return st;
  return create_builder(fn, robot, mo.goal == hdc::BodySet::ThreePoint ? HDC_BODIES_3POINT : HDC_BODIES_FULL, mo.terms,
                        out);
}

hdc_status hdc_obs_builder_set_latency(hdc_obs_builder* builder, double seconds) {
  static const char* fn = "hdc_obs_builder_set_latency";
  HDC_CHECK_ARG(builder, fn, "builder is NULL");
  const hdc::Status st = builder->builder.set_latency(seconds);
  if (st == hdc::Status::State)
    return hdc::capi::fail(HDC_E_STATE, std::string(fn) + ": this builder has no latency term "
                                                          "(create it with hdc_obs_builder_create_for_model)");
  HDC_CHECK_ARG(st == hdc::Status::Ok, fn, "seconds = " + std::to_string(seconds) + " is outside [0, 1] s");
  return HDC_OK;
}

hdc_status hdc_obs_builder_set_prev_action(hdc_obs_builder* builder, const float* targets) {
  static const char* fn = "hdc_obs_builder_set_prev_action";
  HDC_CHECK_ARG(builder, fn, "builder is NULL");
  HDC_CHECK_ARG(targets, fn, "targets is NULL");
  const hdc::Status st = builder->builder.set_prev_action(targets);
  if (st == hdc::Status::State)
    return hdc::capi::fail(HDC_E_STATE, std::string(fn) + ": this builder has no prev_action term "
                                                          "(create it with hdc_obs_builder_create_for_model)");
  if (st == hdc::Status::NonFinite) return hdc::capi::fail(HDC_E_NONFINITE, std::string(fn) + ": targets hold a NaN/Inf");
  return HDC_OK;
}

void hdc_obs_builder_free(hdc_obs_builder* builder) { delete builder; }

int32_t hdc_obs_builder_dim(const hdc_obs_builder* builder) { return builder ? builder->builder.dim() : 0; }

int32_t hdc_obs_builder_num_bodies(const hdc_obs_builder* builder) { return builder ? builder->builder.num_bodies() : 0; }

uint32_t hdc_obs_builder_terms(const hdc_obs_builder* builder) {
  if (!builder) return 0;
  return (builder->builder.has_latency_term() ? HDC_OBS_TERM_LATENCY : 0u) |
         (builder->builder.has_prev_action_term() ? HDC_OBS_TERM_PREV_ACTION : 0u);
}

hdc_status hdc_obs_builder_build(hdc_obs_builder* builder, const hdc_robot_state* state, const double* ref_pos_xyz,
                                 const double* ref_vel_xyz, float* out) {
  static const char* fn = "hdc_obs_builder_build";
  HDC_CHECK_ARG(builder, fn, "builder is NULL");
  HDC_CHECK_ARG(state, fn, "state is NULL");
  HDC_CHECK_ARG(state->root_pos, fn, "state->root_pos is NULL");
  HDC_CHECK_ARG(state->root_quat_wxyz, fn, "state->root_quat_wxyz is NULL");
  HDC_CHECK_ARG(state->q, fn, "state->q is NULL");
  HDC_CHECK_ARG(state->qd, fn, "state->qd is NULL");
  HDC_CHECK_ARG(state->imu_gyro, fn, "state->imu_gyro is NULL");
  HDC_CHECK_ARG(state->imu_quat_wxyz, fn, "state->imu_quat_wxyz is NULL");
  HDC_CHECK_ARG(ref_pos_xyz, fn, "ref_pos_xyz is NULL");
  HDC_CHECK_ARG(ref_vel_xyz, fn, "ref_vel_xyz is NULL");
  HDC_CHECK_ARG(out, fn, "out is NULL");
  // Copy into the pre-sized workspace: no allocation, nothing that throws.
  hdc::RobotState& s = builder->state;
  const int nj = static_cast<int>(s.q.size()), nb = builder->builder.num_bodies();
  s.root_pos = Eigen::Map<const Eigen::Vector3d>(state->root_pos);
  const double* rq = state->root_quat_wxyz;
  const double* iq = state->imu_quat_wxyz;
  s.root_quat = Eigen::Quaterniond(rq[0], rq[1], rq[2], rq[3]);
  s.imu_quat = Eigen::Quaterniond(iq[0], iq[1], iq[2], iq[3]);
  HDC_CHECK_ARG(s.root_quat.norm() > 1e-9, fn, "quaternion is zero: state->root_quat_wxyz");
  HDC_CHECK_ARG(s.imu_quat.norm() > 1e-9, fn, "quaternion is zero: state->imu_quat_wxyz");
  s.q = Eigen::Map<const Eigen::VectorXd>(state->q, nj);
  s.qd = Eigen::Map<const Eigen::VectorXd>(state->qd, nj);
  s.imu_gyro = Eigen::Map<const Eigen::Vector3d>(state->imu_gyro);
  builder->ref_pos = Eigen::Map<const Eigen::Matrix3Xd>(ref_pos_xyz, 3, nb);
  builder->ref_vel = Eigen::Map<const Eigen::Matrix3Xd>(ref_vel_xyz, 3, nb);
  const hdc::Status st = builder->builder.build(s, builder->ref_pos, builder->ref_vel, out);
  if (st == hdc::Status::NonFinite)
    return hdc::capi::fail(HDC_E_NONFINITE, fn, "the observation holds a NaN/Inf (check the inputs)");
  if (st != hdc::Status::Ok) return hdc::capi::fail(hdc::capi::to_c(st), std::string(fn) + ": " + hdc::status_name(st));
  return HDC_OK;
}

hdc_status hdc_model_check_obs_builder(const hdc_model* model, const hdc_obs_builder* builder) {
  static const char* fn = "hdc_model_check_obs_builder";
  HDC_CHECK_ARG(model, fn, "model is NULL");
  HDC_CHECK_ARG(builder, fn, "builder is NULL");
  const hdc::ModelConfig& c = model->model->model_config();
  const int od = builder->builder.dim(), nj = static_cast<int>(builder->state.q.size());
  if (c.obs_dim != od) {
    const char* hint = (c.obs_dim > od && c.obs_dim <= od + 1 + nj) || (od > c.obs_dim && od <= c.obs_dim + 1 + nj)
                           ? " (optional observation terms differ: use hdc_obs_builder_create_for_model)"
                           : "";
    return hdc::capi::fail(HDC_E_SHAPE, std::string(fn) + ": the model's obs_dim is " + std::to_string(c.obs_dim) +
                                            ", the observation builder writes " + std::to_string(od) + " values" + hint);
  }
  if (c.action_dim != nj)
    return hdc::capi::fail(HDC_E_SHAPE, std::string(fn) + ": the model's action_dim is " + std::to_string(c.action_dim) +
                                            ", the robot has " + std::to_string(nj) + " joints");
  return HDC_OK;
}

}  // extern "C"
