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
