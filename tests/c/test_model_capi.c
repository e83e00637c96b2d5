/* The model / controller C API compiled as C99, on the committed tiny fixture. */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hdc.h"

#include "expect.h"

#define MODEL HDC_TEST_DATA_DIR "/parity/tiny_x0.safetensors"

static void fill(float* x, int n, float base) {
  int i;
  for (i = 0; i < n; ++i) x[i] = base + 0.1f * (float)((i * 7) % 11) - 0.5f;
}

/* Model metadata: what robot and observation each fixture was trained for (hdc.config "robot",
 * "control_hz", "observation"), and the refusals. */
static void check_metadata(void) {
  hdc_model *h1 = NULL, *terms = NULL, *bare = NULL;
  const char* name = NULL;
  double hz = -1;
  hdc_body_set goal = HDC_BODIES_FULL;
  uint32_t flags = 99;
  hdc_model_info info;

  EXPECT(hdc_model_load(HDC_TEST_DATA_DIR "/h1_tiny_3point.safetensors", &h1) == HDC_OK);
  EXPECT(hdc_model_load(HDC_TEST_DATA_DIR "/h1_tiny_full_terms.safetensors", &terms) == HDC_OK);
  EXPECT(hdc_model_load(MODEL, &bare) == HDC_OK); /* no robot, control_hz or observation */
  if (!h1 || !terms || !bare) return;
  EXPECT(hdc_model_robot_name(h1, &name) == HDC_OK && name && strcmp(name, "unitree_h1") == 0);
  EXPECT(hdc_model_control_hz(h1, &hz) == HDC_OK && hz == 50.0);
  EXPECT(hdc_model_goal(h1, &goal) == HDC_OK && goal == HDC_BODIES_3POINT);
  EXPECT(hdc_model_goal(terms, &goal) == HDC_OK && goal == HDC_BODIES_FULL);
  EXPECT(hdc_model_obs_terms(h1, &flags) == HDC_OK && flags == 0);
  EXPECT(hdc_model_obs_terms(terms, &flags) == HDC_OK && flags == (HDC_OBS_TERM_LATENCY | HDC_OBS_TERM_PREV_ACTION));
  EXPECT(hdc_model_info_get(h1, &info) == HDC_OK);
  EXPECT(hdc_model_num_joints(h1) == 19 && hdc_model_num_joints(h1) == info.action_dim);
  EXPECT(hdc_model_joint_name(h1, 0, &name) == HDC_OK && strcmp(name, "left_hip_yaw_joint") == 0);
  EXPECT(hdc_model_joint_name(terms, 18, &name) == HDC_OK && strcmp(name, "right_elbow_joint") == 0);
  /* a file without the optional sections */
  EXPECT(hdc_model_robot_name(bare, &name) == HDC_OK && name && strcmp(name, "") == 0);
  EXPECT(hdc_model_control_hz(bare, &hz) == HDC_OK && hz == 0.0);
  EXPECT(hdc_model_obs_terms(bare, &flags) == HDC_OK && flags == 0);
  EXPECT(hdc_model_num_joints(bare) == 0);
  EXPECT(hdc_model_goal(bare, &goal) == HDC_E_FORMAT);
  EXPECT(strstr(hdc_last_error(), "hdc_model_goal") && strstr(hdc_last_error(), "tiny_x0.safetensors") &&
         strstr(hdc_last_error(), "has no \"observation.goal\""));
  EXPECT(hdc_model_joint_name(bare, 0, &name) == HDC_E_INVALID_ARGUMENT && name == NULL);
  EXPECT(strstr(hdc_last_error(), "hdc_model_joint_name: joint = 0 is outside [0, 0)") != NULL);
  /* refusals */
  name = "x";
  EXPECT(hdc_model_joint_name(h1, 19, &name) == HDC_E_INVALID_ARGUMENT && name == NULL);
  EXPECT(strstr(hdc_last_error(), "hdc_model_joint_name: joint = 19 is outside [0, 19)") != NULL);
  EXPECT(hdc_model_joint_name(h1, -3, &name) == HDC_E_INVALID_ARGUMENT);
  EXPECT(strstr(hdc_last_error(), "joint = -3") != NULL);
  EXPECT(hdc_model_joint_name(NULL, 0, &name) == HDC_E_INVALID_ARGUMENT);
  EXPECT(strstr(hdc_last_error(), "hdc_model_joint_name: model is NULL") != NULL);
  EXPECT(hdc_model_joint_name(h1, 0, NULL) == HDC_E_INVALID_ARGUMENT);
  EXPECT(strstr(hdc_last_error(), "out is NULL") != NULL);
  EXPECT(hdc_model_num_joints(NULL) == 0);
  name = "x";
  EXPECT(hdc_model_robot_name(NULL, &name) == HDC_E_INVALID_ARGUMENT && name == NULL);
  EXPECT(strstr(hdc_last_error(), "hdc_model_robot_name: model is NULL") != NULL);
  EXPECT(hdc_model_robot_name(h1, NULL) == HDC_E_INVALID_ARGUMENT);
  EXPECT(strstr(hdc_last_error(), "hdc_model_robot_name: out is NULL") != NULL);
  EXPECT(hdc_model_control_hz(NULL, &hz) == HDC_E_INVALID_ARGUMENT);
  EXPECT(strstr(hdc_last_error(), "hdc_model_control_hz: model is NULL") != NULL);
  EXPECT(hdc_model_control_hz(h1, NULL) == HDC_E_INVALID_ARGUMENT);
  EXPECT(strstr(hdc_last_error(), "hdc_model_control_hz: out is NULL") != NULL);
  EXPECT(hdc_model_goal(NULL, &goal) == HDC_E_INVALID_ARGUMENT);
  EXPECT(strstr(hdc_last_error(), "hdc_model_goal: model is NULL") != NULL);
  EXPECT(hdc_model_goal(h1, NULL) == HDC_E_INVALID_ARGUMENT);
  EXPECT(strstr(hdc_last_error(), "hdc_model_goal: out is NULL") != NULL);
  EXPECT(hdc_model_obs_terms(NULL, &flags) == HDC_E_INVALID_ARGUMENT);
  EXPECT(strstr(hdc_last_error(), "hdc_model_obs_terms: model is NULL") != NULL);
  EXPECT(hdc_model_obs_terms(h1, NULL) == HDC_E_INVALID_ARGUMENT);
  EXPECT(strstr(hdc_last_error(), "hdc_model_obs_terms: out is NULL") != NULL);
  hdc_model_free(bare);
  hdc_model_free(terms);
  hdc_model_free(h1);
}

int main(void) {
  hdc_model* m = NULL;
  hdc_model_info info;
  hdc_controller *a = NULL, *b = NULL, *c = NULL;
  hdc_controller_params p;
  float obs[2 * 7], noisy[4 * 3], out1[4 * 3], out2[4 * 3], act_a[3], act_b[3], frame[7];
  int32_t levels[4] = {2, 4, 6, 8};
  int i, t, same;

  /* Loading errors carry a status and a message naming the file. */
  EXPECT(hdc_model_load("/nonexistent/m.safetensors", &m) == HDC_E_IO);
  EXPECT(m == NULL);
  EXPECT(strstr(hdc_last_error(), "/nonexistent/m.safetensors") != NULL);
  EXPECT(hdc_model_load(HDC_TEST_DATA_DIR "/parity/tiny_x0.cases.safetensors", &m) == HDC_E_FORMAT);
  EXPECT(strstr(hdc_last_error(), "hdc.config") != NULL);
  EXPECT(hdc_model_load(NULL, &m) == HDC_E_INVALID_ARGUMENT);
  EXPECT(hdc_model_load(MODEL, NULL) == HDC_E_INVALID_ARGUMENT);

  EXPECT(hdc_model_load(MODEL, &m) == HDC_OK);
  if (!m) return 1;
  EXPECT(hdc_model_info_get(m, &info) == HDC_OK);
  EXPECT(info.obs_dim == 7 && info.action_dim == 3 && info.obs_horizon == 2 && info.action_horizon == 4);
  EXPECT(info.num_levels == 8 && info.evals_per_tick == 1 && info.num_params > 1000);
  EXPECT(hdc_model_info_get(NULL, &info) == HDC_E_INVALID_ARGUMENT);

  /* Raw forward: deterministic, finite; bad levels and non-finite inputs refused. */
  fill(obs, 14, 0.0f);
  fill(noisy, 12, 0.3f);
  EXPECT(hdc_model_forward(m, obs, noisy, levels, out1) == HDC_OK);
  EXPECT(hdc_model_forward(m, obs, noisy, levels, out2) == HDC_OK);
  EXPECT(memcmp(out1, out2, sizeof out1) == 0);
  for (i = 0; i < 12; ++i) EXPECT(isfinite(out1[i]));
  levels[3] = 9;
  EXPECT(hdc_model_forward(m, obs, noisy, levels, out2) == HDC_E_INVALID_ARGUMENT);
  EXPECT(strstr(hdc_last_error(), "levels[3] = 9") != NULL);
  levels[3] = 8;
  obs[5] = NAN;
  EXPECT(hdc_model_forward(m, obs, noisy, levels, out2) == HDC_E_NONFINITE);
  obs[5] = 0.0f;
  EXPECT(hdc_model_forward(m, obs, NULL, levels, out2) == HDC_E_INVALID_ARGUMENT);
  /* Finite but absurd inputs (+-FLT_MAX) overflow the network: the non-finite output is a
   * status, never HDC_OK (issue 27, class 6). */
  for (i = 0; i < 14; ++i) obs[i] = (i % 2) ? FLT_MAX : -FLT_MAX;
  for (i = 0; i < 12; ++i) noisy[i] = (i % 2) ? -FLT_MAX : FLT_MAX;
  EXPECT(hdc_model_forward(m, obs, noisy, levels, out2) == HDC_E_NONFINITE);
  EXPECT(strstr(hdc_last_error(), "is not finite (the inputs overflow the network)") != NULL);
  fill(noisy, 12, 0.3f);
  fill(obs, 14, 0.0f);
  EXPECT(hdc_model_forward(m, obs, noisy, levels, out2) == HDC_OK); /* and the next good call is fine */
  EXPECT(memcmp(out1, out2, sizeof out1) == 0);

  /* Controllers. */
  hdc_controller_default_params(&p);
  EXPECT(p.seed == 0 && p.evals_per_tick == 0 && p.obs_clip == 10.0f && p.action_clip == 10.0f);
  p.obs_clip = 0.0f; /* clip levels must be > 0 (NaN too) */
  EXPECT(hdc_controller_create(m, &p, &a) == HDC_E_INVALID_ARGUMENT);
  EXPECT(a == NULL && strstr(hdc_last_error(), "obs_clip") != NULL);
  p.obs_clip = 10.0f;
  p.action_clip = NAN;
  EXPECT(hdc_controller_create(m, &p, &a) == HDC_E_INVALID_ARGUMENT);
  p.action_clip = 10.0f;
  p.evals_per_tick = 3; /* must divide N/T_a = 2 */
  EXPECT(hdc_controller_create(m, &p, &a) == HDC_E_INVALID_ARGUMENT);
  EXPECT(a == NULL);
  p.evals_per_tick = 0;
  p.seed = 42;
  EXPECT(hdc_controller_create(m, &p, &a) == HDC_OK);
  EXPECT(hdc_controller_create(m, &p, &b) == HDC_OK);
  EXPECT(hdc_controller_create(NULL, &p, &c) == HDC_E_INVALID_ARGUMENT);
  EXPECT(c == NULL);
  hdc_model_free(m); /* the controllers keep the model alive */
  m = NULL;
  fill(frame, 7, 0.0f);
  EXPECT(hdc_controller_step(a, frame, act_a) == HDC_E_STATE);
  EXPECT(hdc_controller_reset(a, frame) == HDC_OK);
  EXPECT(hdc_controller_reset(b, frame) == HDC_OK);
  same = 1;
  for (t = 0; t < 20; ++t) {
    fill(frame, 7, 0.05f * (float)t);
    if (t == 7) { /* a rejects a NaN frame and must be exactly where b is */
      frame[3] = NAN;
      EXPECT(hdc_controller_step(a, frame, act_a) == HDC_E_NONFINITE);
      EXPECT(strstr(hdc_last_error(), "non-finite") != NULL);
      frame[3] = 0.0f;
      fill(frame, 7, 0.05f * (float)t);
    }
    EXPECT(hdc_controller_step(a, frame, act_a) == HDC_OK);
    EXPECT(hdc_controller_step(b, frame, act_b) == HDC_OK);
    for (i = 0; i < 3; ++i) {
      EXPECT(isfinite(act_a[i]));
      if (act_a[i] != act_b[i]) same = 0;
    }
  }
  EXPECT(same);
  EXPECT(hdc_controller_step(a, NULL, act_a) == HDC_E_INVALID_ARGUMENT);
  EXPECT(hdc_controller_reset(NULL, frame) == HDC_E_INVALID_ARGUMENT);
  hdc_controller_free(a);
  hdc_controller_free(b);
  hdc_controller_free(NULL);
  hdc_model_free(NULL);
  check_metadata();
  if (failures) fprintf(stderr, "%d failure(s)\n", failures);
  return failures ? 1 : 0;
}
