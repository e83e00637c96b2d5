/* The robot / observation part of the C API, compiled as C99: loading, body positions against
 * the facts table, observation layout, and every error status with its message. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hdc.h"

#include "expect.h"

static int has(const char* text, const char* part) { return strstr(text, part) != NULL; }

int main(void) {
  const char* spec = HDC_SOURCE_DIR "/robots/h1/h1.json";
  hdc_robot* robot = NULL;
  hdc_obs_builder *three = NULL, *full = NULL, *lat = NULL;
  double q[19] = {0}, qd[19] = {0}, pos[3] = {0, 0, 0}, quat[4] = {1, 0, 0, 0}, gyro[3] = {0.1, -0.2, 0.3};
  double xyz[3 * 23], ref_vel[3 * 23];
  float obs[251], obs_lat[271], prev[19];
  hdc_model* terms_model = NULL;
  hdc_robot_state state;
  int i;
  const char* name = NULL;
  double dt = 0, lower[19], upper[19], vel[19], effort[19], kp[19], kd[19], home_q[19], home_pos[3], home_quat[4];

  /* errors before anything is loaded */
  EXPECT(hdc_robot_load(NULL, &robot) == HDC_E_INVALID_ARGUMENT);
  EXPECT(hdc_robot_load("/nonexistent/h1.json", &robot) == HDC_E_IO);
  EXPECT(has(hdc_last_error(), "/nonexistent/h1.json"));
  EXPECT(robot == NULL);
  EXPECT(hdc_robot_load(HDC_TEST_DATA_DIR "/motion_bad_nan.csv", &robot) == HDC_E_FORMAT);
  EXPECT(has(hdc_last_error(), "not valid JSON"));
  EXPECT(hdc_robot_num_joints(NULL) == 0);
  hdc_robot_free(NULL);
  hdc_obs_builder_free(NULL);

  EXPECT(hdc_robot_load(spec, &robot) == HDC_OK);
  if (!robot) return 1;
  EXPECT(hdc_robot_num_joints(robot) == 19);
  EXPECT(hdc_robot_num_bodies(robot, HDC_BODIES_3POINT) == 3);
  EXPECT(hdc_robot_num_bodies(robot, HDC_BODIES_FULL) == 23);
  EXPECT(hdc_robot_num_bodies(robot, (hdc_body_set)7) == 0);

  /* Metadata: the values of robots/h1/h1.json. */
  EXPECT(hdc_robot_name(robot, &name) == HDC_OK && name && strcmp(name, "unitree_h1") == 0);
  EXPECT(hdc_robot_control_dt(robot, &dt) == HDC_OK && dt == 0.02); /* 50 Hz */
  EXPECT(hdc_robot_joint_name(robot, 0, &name) == HDC_OK && strcmp(name, "left_hip_yaw_joint") == 0);
  EXPECT(hdc_robot_joint_name(robot, 3, &name) == HDC_OK && strcmp(name, "left_knee_joint") == 0);
  EXPECT(hdc_robot_joint_name(robot, 18, &name) == HDC_OK && strcmp(name, "right_elbow_joint") == 0);
  EXPECT(hdc_robot_joint_limits(robot, lower, upper, vel, effort) == HDC_OK);
  EXPECT(lower[3] == -0.26 && upper[3] == 2.05 && vel[3] == 14 && effort[3] == 300); /* left_knee_joint */
  EXPECT(lower[13] == -1.3 && upper[13] == 4.45 && vel[13] == 20 && effort[13] == 18); /* left_shoulder_yaw */
  EXPECT(hdc_robot_joint_gains(robot, kp, kd) == HDC_OK);
  EXPECT(kp[3] == 300 && kd[3] == 6 && kp[4] == 40 && kd[4] == 2 && kp[10] == 300 && kp[18] == 100 && kd[18] == 2);
  EXPECT(hdc_robot_home_pose(robot, home_pos, home_quat, home_q) == HDC_OK);
  EXPECT(home_pos[0] == 0 && home_pos[1] == 0 && home_pos[2] == 0.98);
  EXPECT(home_quat[0] == 1 && home_quat[1] == 0 && home_quat[2] == 0 && home_quat[3] == 0);
  for (i = 0; i < 19; ++i) {
    /* hip_pitch -0.4, knee 0.8, ankle -0.4 on both legs; the rest 0 */
    const double want = (i == 2 || i == 7 || i == 4 || i == 9) ? -0.4 : (i == 3 || i == 8) ? 0.8 : 0.0;
    EXPECT(home_q[i] == want);
  }
  EXPECT(hdc_robot_body_name(robot, HDC_BODIES_3POINT, 0, &name) == HDC_OK && strcmp(name, "left_hand") == 0);
  EXPECT(hdc_robot_body_name(robot, HDC_BODIES_3POINT, 2, &name) == HDC_OK && strcmp(name, "head") == 0);
  EXPECT(hdc_robot_body_name(robot, HDC_BODIES_FULL, 0, &name) == HDC_OK && strcmp(name, "pelvis") == 0);
  EXPECT(hdc_robot_body_name(robot, HDC_BODIES_FULL, 20, &name) == HDC_OK && strcmp(name, "left_hand") == 0);
  EXPECT(hdc_robot_body_name(robot, HDC_BODIES_FULL, 22, &name) == HDC_OK && strcmp(name, "head") == 0);
  EXPECT(hdc_robot_imu_body(robot, &name) == HDC_OK && strcmp(name, "torso_link") == 0);
  /* ... and their refusals: NULL handles and pointers, indices out of range, unknown sets. */
  EXPECT(hdc_robot_name(NULL, &name) == HDC_E_INVALID_ARGUMENT && name == NULL);
  EXPECT(has(hdc_last_error(), "hdc_robot_name: robot is NULL"));
  EXPECT(hdc_robot_name(robot, NULL) == HDC_E_INVALID_ARGUMENT && has(hdc_last_error(), "out is NULL"));
  EXPECT(hdc_robot_control_dt(NULL, &dt) == HDC_E_INVALID_ARGUMENT && has(hdc_last_error(), "robot is NULL"));
  EXPECT(hdc_robot_control_dt(robot, NULL) == HDC_E_INVALID_ARGUMENT);
  EXPECT(has(hdc_last_error(), "hdc_robot_control_dt: out is NULL"));
  name = "x";
  EXPECT(hdc_robot_joint_name(robot, 19, &name) == HDC_E_INVALID_ARGUMENT && name == NULL);
  EXPECT(has(hdc_last_error(), "hdc_robot_joint_name: joint = 19 is outside [0, 19)"));
  EXPECT(hdc_robot_joint_name(robot, -1, &name) == HDC_E_INVALID_ARGUMENT);
  EXPECT(has(hdc_last_error(), "joint = -1 is outside [0, 19)"));
  EXPECT(hdc_robot_joint_name(NULL, 0, &name) == HDC_E_INVALID_ARGUMENT && has(hdc_last_error(), "robot is NULL"));
  EXPECT(hdc_robot_joint_name(robot, 0, NULL) == HDC_E_INVALID_ARGUMENT && has(hdc_last_error(), "out is NULL"));
  EXPECT(hdc_robot_joint_limits(NULL, lower, upper, vel, effort) == HDC_E_INVALID_ARGUMENT);
  EXPECT(hdc_robot_joint_limits(robot, NULL, upper, vel, effort) == HDC_E_INVALID_ARGUMENT);
  EXPECT(has(hdc_last_error(), "hdc_robot_joint_limits: lower is NULL"));
  EXPECT(hdc_robot_joint_limits(robot, lower, NULL, vel, effort) == HDC_E_INVALID_ARGUMENT);
  EXPECT(has(hdc_last_error(), "upper is NULL"));
  EXPECT(hdc_robot_joint_limits(robot, lower, upper, NULL, effort) == HDC_E_INVALID_ARGUMENT);
  EXPECT(has(hdc_last_error(), "velocity is NULL"));
  EXPECT(hdc_robot_joint_limits(robot, lower, upper, vel, NULL) == HDC_E_INVALID_ARGUMENT);
  EXPECT(has(hdc_last_error(), "effort is NULL"));
  EXPECT(hdc_robot_joint_gains(NULL, kp, kd) == HDC_E_INVALID_ARGUMENT && has(hdc_last_error(), "robot is NULL"));
  EXPECT(hdc_robot_joint_gains(robot, NULL, kd) == HDC_E_INVALID_ARGUMENT && has(hdc_last_error(), "kp is NULL"));
  EXPECT(hdc_robot_joint_gains(robot, kp, NULL) == HDC_E_INVALID_ARGUMENT && has(hdc_last_error(), "kd is NULL"));
  EXPECT(hdc_robot_home_pose(NULL, home_pos, home_quat, home_q) == HDC_E_INVALID_ARGUMENT);
  EXPECT(hdc_robot_home_pose(robot, NULL, home_quat, home_q) == HDC_E_INVALID_ARGUMENT);
  EXPECT(has(hdc_last_error(), "hdc_robot_home_pose: root_pos is NULL"));
  EXPECT(hdc_robot_home_pose(robot, home_pos, NULL, home_q) == HDC_E_INVALID_ARGUMENT);
  EXPECT(has(hdc_last_error(), "root_quat_wxyz is NULL"));
  EXPECT(hdc_robot_home_pose(robot, home_pos, home_quat, NULL) == HDC_E_INVALID_ARGUMENT);
  EXPECT(has(hdc_last_error(), "q is NULL"));
  name = "x";
  EXPECT(hdc_robot_body_name(robot, HDC_BODIES_3POINT, 3, &name) == HDC_E_INVALID_ARGUMENT && name == NULL);
  EXPECT(has(hdc_last_error(), "hdc_robot_body_name: body = 3 is outside [0, 3) in the 3point set"));
  EXPECT(hdc_robot_body_name(robot, HDC_BODIES_FULL, 23, &name) == HDC_E_INVALID_ARGUMENT);
  EXPECT(has(hdc_last_error(), "body = 23 is outside [0, 23) in the full set"));
  EXPECT(hdc_robot_body_name(robot, HDC_BODIES_FULL, -1, &name) == HDC_E_INVALID_ARGUMENT);
  EXPECT(hdc_robot_body_name(robot, (hdc_body_set)5, 0, &name) == HDC_E_INVALID_ARGUMENT);
  EXPECT(has(hdc_last_error(), "set = 5 is not a hdc_body_set"));
  EXPECT(hdc_robot_body_name(NULL, HDC_BODIES_3POINT, 0, &name) == HDC_E_INVALID_ARGUMENT);
  EXPECT(has(hdc_last_error(), "robot is NULL"));
  EXPECT(hdc_robot_body_name(robot, HDC_BODIES_3POINT, 0, NULL) == HDC_E_INVALID_ARGUMENT);
  EXPECT(has(hdc_last_error(), "out is NULL"));
  EXPECT(hdc_robot_imu_body(NULL, &name) == HDC_E_INVALID_ARGUMENT && name == NULL);
  EXPECT(has(hdc_last_error(), "hdc_robot_imu_body: robot is NULL"));
  EXPECT(hdc_robot_imu_body(robot, NULL) == HDC_E_INVALID_ARGUMENT && has(hdc_last_error(), "out is NULL"));

  /* zero pose, pelvis at (1, 2, 1): hands and head (docs/robot.md "Forward kinematics and home pose") */
  pos[0] = 1, pos[1] = 2, pos[2] = 1;
  EXPECT(hdc_robot_body_positions(robot, HDC_BODIES_3POINT, pos, quat, q, xyz) == HDC_OK);
  EXPECT(fabs(xyz[0] - (1 + 0.3185)) < 1e-5 && fabs(xyz[1] - (2 + 0.21353)) < 1e-5 && fabs(xyz[2] - (1 + 0.10661)) < 1e-5);
  EXPECT(fabs(xyz[3] - (1 + 0.3185)) < 1e-5 && fabs(xyz[4] - (2 - 0.21353)) < 1e-5);
  EXPECT(fabs(xyz[6] - 1) < 1e-12 && fabs(xyz[7] - 2) < 1e-12 && fabs(xyz[8] - 1.75) < 1e-12);
  EXPECT(hdc_robot_body_positions(robot, (hdc_body_set)-1, pos, quat, q, xyz) == HDC_E_INVALID_ARGUMENT);
  EXPECT(has(hdc_last_error(), "is not a hdc_body_set"));
  EXPECT(hdc_robot_body_positions(robot, HDC_BODIES_FULL, pos, quat, NULL, xyz) == HDC_E_INVALID_ARGUMENT);
  q[3] = NAN;
  EXPECT(hdc_robot_body_positions(robot, HDC_BODIES_FULL, pos, quat, q, xyz) == HDC_E_NONFINITE);
  q[3] = 0;
  quat[0] = 0;
  EXPECT(hdc_robot_body_positions(robot, HDC_BODIES_FULL, pos, quat, q, xyz) == HDC_E_INVALID_ARGUMENT);
  EXPECT(has(hdc_last_error(), "zero"));
  quat[0] = 1;

  /* observation builders; the robot may be freed first */
  EXPECT(hdc_obs_builder_create(robot, HDC_BODIES_FULL, &full) == HDC_OK);
  EXPECT(hdc_obs_builder_create(robot, (hdc_body_set)2, &three) == HDC_E_INVALID_ARGUMENT);
  EXPECT(three == NULL);
  EXPECT(hdc_obs_builder_create(robot, HDC_BODIES_3POINT, &three) == HDC_OK);
  EXPECT(hdc_obs_builder_dim(three) == 71);
  EXPECT(hdc_obs_builder_dim(full) == 251);
  EXPECT(hdc_obs_builder_dim(NULL) == 0);
  /* A model with both optional terms gets its builder from its own hdc.config. */
  EXPECT(hdc_model_load(HDC_TEST_DATA_DIR "/h1_tiny_full_terms.safetensors", &terms_model) == HDC_OK);
  EXPECT(hdc_obs_builder_create_for_model(robot, NULL, &lat) == HDC_E_INVALID_ARGUMENT);
  EXPECT(hdc_obs_builder_create_for_model(NULL, terms_model, &lat) == HDC_E_INVALID_ARGUMENT);
  EXPECT(hdc_obs_builder_create_for_model(robot, terms_model, &lat) == HDC_OK);
  EXPECT(hdc_model_check_obs_builder(terms_model, lat) == HDC_OK);
  EXPECT(hdc_model_check_obs_builder(terms_model, full) == HDC_E_SHAPE);
  EXPECT(has(hdc_last_error(), "hdc_obs_builder_create_for_model"));
  hdc_model_free(terms_model);

  /* Reference = the robot's own bodies: Δp = 0, p̂ − p_root = body offsets, v̂ as given. */
  for (i = 0; i < 19; ++i) q[i] = 0.01 * i, qd[i] = -0.02 * i;
  EXPECT(hdc_robot_body_positions(robot, HDC_BODIES_FULL, pos, quat, q, xyz) == HDC_OK);
  hdc_robot_free(robot);
  for (i = 0; i < 3 * 23; ++i) ref_vel[i] = 0.001 * i;
  state.root_pos = pos;
  state.root_quat_wxyz = quat;
  state.q = q;
  state.qd = qd;
  state.imu_gyro = gyro;
  state.imu_quat_wxyz = quat;
  EXPECT(hdc_obs_builder_build(full, &state, xyz, ref_vel, obs) == HDC_OK);
  for (i = 0; i < 19; ++i) EXPECT(obs[i] == (float)q[i] && obs[19 + i] == (float)qd[i]);
  EXPECT(obs[38] == (float)0.1 && obs[39] == (float)-0.2 && obs[40] == (float)0.3);
  EXPECT(obs[41] == 0.0f && obs[42] == 0.0f && obs[43] == -1.0f);
  for (i = 0; i < 69; ++i) {
    EXPECT(fabs(obs[44 + i]) < 1e-6);
    EXPECT(fabs(obs[44 + 69 + i] - (xyz[i] - pos[i % 3])) < 1e-6);
    EXPECT(fabs(obs[44 + 138 + i] - ref_vel[i]) < 1e-6);
  }
  EXPECT(hdc_obs_builder_build(full, NULL, xyz, ref_vel, obs) == HDC_E_INVALID_ARGUMENT);
  state.qd = NULL;
  EXPECT(hdc_obs_builder_build(full, &state, xyz, ref_vel, obs) == HDC_E_INVALID_ARGUMENT);
  EXPECT(has(hdc_last_error(), "hdc_obs_builder_build"));
  state.qd = qd;
  qd[0] = INFINITY;
  EXPECT(hdc_obs_builder_build(three, &state, xyz, ref_vel, obs) == HDC_E_NONFINITE);
  EXPECT(has(hdc_last_error(), "NaN/Inf"));

  /* The optional terms: the same values, then the latency and the previous action; plain
   * builders refuse them. */
  qd[0] = 0;
  EXPECT(hdc_obs_builder_dim(lat) == 251 + 1 + 19);
  EXPECT(hdc_obs_builder_num_bodies(lat) == 23 && hdc_obs_builder_num_bodies(three) == 3);
  EXPECT(hdc_obs_builder_num_bodies(NULL) == 0);
  EXPECT(hdc_obs_builder_terms(lat) == (HDC_OBS_TERM_LATENCY | HDC_OBS_TERM_PREV_ACTION));
  EXPECT(hdc_obs_builder_terms(full) == 0 && hdc_obs_builder_terms(three) == 0);
  EXPECT(hdc_obs_builder_terms(NULL) == 0);
  EXPECT(hdc_obs_builder_set_latency(full, 0.05) == HDC_E_STATE);
  EXPECT(has(hdc_last_error(), "hdc_obs_builder_create_for_model"));
  EXPECT(hdc_obs_builder_set_prev_action(full, prev) == HDC_E_STATE);
  EXPECT(hdc_obs_builder_set_latency(lat, -1.0) == HDC_E_INVALID_ARGUMENT);
  EXPECT(hdc_obs_builder_set_latency(NULL, 0.05) == HDC_E_INVALID_ARGUMENT);
  /* Outside [0, 1] s (issue 27: 1e300 once overflowed the float term and every later build failed). */
  EXPECT(hdc_obs_builder_set_latency(lat, 1e300) == HDC_E_INVALID_ARGUMENT);
  EXPECT(has(hdc_last_error(), "is outside [0, 1] s"));
  EXPECT(hdc_obs_builder_set_latency(lat, 3.5e38) == HDC_E_INVALID_ARGUMENT);
  EXPECT(hdc_obs_builder_set_latency(lat, 1.0000001) == HDC_E_INVALID_ARGUMENT);
  EXPECT(hdc_obs_builder_set_latency(lat, NAN) == HDC_E_INVALID_ARGUMENT);
  EXPECT(hdc_obs_builder_set_latency(lat, 1.0) == HDC_OK);
  EXPECT(hdc_obs_builder_set_latency(lat, 0.05) == HDC_OK);
  for (i = 0; i < 19; ++i) prev[i] = 0.1f * (float)i;
  EXPECT(hdc_obs_builder_set_prev_action(lat, prev) == HDC_OK);
  prev[3] = NAN;
  EXPECT(hdc_obs_builder_set_prev_action(lat, prev) == HDC_E_NONFINITE);  /* kept the last good one */
  EXPECT(hdc_obs_builder_set_prev_action(lat, NULL) == HDC_E_INVALID_ARGUMENT);
  EXPECT(hdc_obs_builder_build(full, &state, xyz, ref_vel, obs) == HDC_OK);
  EXPECT(hdc_obs_builder_build(lat, &state, xyz, ref_vel, obs_lat) == HDC_OK);
  for (i = 0; i < 251; ++i) EXPECT(obs_lat[i] == obs[i]);
  EXPECT(obs_lat[251] == 0.05f);
  for (i = 0; i < 19; ++i) EXPECT(obs_lat[252 + i] == 0.1f * (float)i);
  hdc_obs_builder_free(lat);

  hdc_obs_builder_free(three);
  hdc_obs_builder_free(full);
  if (failures) fprintf(stderr, "%d failure(s)\n", failures);
  return failures ? 1 : 0;
}
