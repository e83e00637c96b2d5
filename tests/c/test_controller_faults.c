/* The controller under faults, through the C API (C99): each injected fault gives its status,
 * a finite safe action and the documented counters (docs/reliability.md, "Controller faults");
 * a NULL for every pointer argument of every function gives HDC_E_INVALID_ARGUMENT with a
 * message naming that argument. Model: the committed tiny fixture (obs_dim 7, action_dim 3). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hdc.h"

#include "expect.h"

#define MODEL HDC_TEST_DATA_DIR "/parity/tiny_x0.safetensors"
#define OD 7
#define AD 3

static void frame(float* x, int t) {
  int i;
  for (i = 0; i < OD; ++i) x[i] = (float)sin(0.3 * t + i);
}

static int all_finite(const float* a, int n) {
  int i;
  for (i = 0; i < n; ++i)
    if (!isfinite(a[i])) return 0;
  return 1;
}

static int has(const char* needle) { return strstr(hdc_last_error(), needle) != NULL; }

/* The status is INVALID_ARGUMENT and the message names the function and the argument. */
#define EXPECT_NULL_ARG(call, fn, arg)                                               \
  do {                                                                               \
    EXPECT((call) == HDC_E_INVALID_ARGUMENT);                                        \
    EXPECT(has(fn ": " arg " is NULL"));                                             \
  } while (0)

static hdc_controller* make(const hdc_model* m, uint64_t seed) {
  hdc_controller_params p;
  hdc_controller* c = NULL;
  hdc_controller_default_params(&p);
  p.seed = seed;
  EXPECT(hdc_controller_create(m, &p, &c) == HDC_OK);
  return c;
}

/* The first `ticks` actions of a controller after reset(frame 0), into out[ticks*AD]. */
static void episode(hdc_controller* c, int ticks, float* out) {
  float f[OD];
  int t;
  frame(f, 0);
  EXPECT(hdc_controller_reset(c, f) == HDC_OK);
  for (t = 0; t < ticks; ++t) {
    frame(f, t + 1);
    EXPECT(hdc_controller_step(c, f, out + t * AD) == HDC_OK);
  }
}

int main(void) {
  hdc_model* m = NULL;
  hdc_model_info info;
  hdc_controller *a = NULL, *b = NULL;
  hdc_controller_faults faults;
  float f[OD], act[AD], last[AD], mean[AD], want[10 * AD], got[10 * AD];
  float lo[AD], hi[AD];
  int i, t, r, same;

  EXPECT(hdc_model_load(MODEL, &m) == HDC_OK);
  if (!m) return 1;
  EXPECT(hdc_model_info_get(m, &info) == HDC_OK);
  EXPECT(info.obs_dim == OD && info.action_dim == AD);

  /* Step before reset: HDC_E_STATE, and the safe action is the model's action mean. */
  a = make(m, 7);
  frame(f, 0);
  for (i = 0; i < AD; ++i) act[i] = NAN;
  EXPECT(hdc_controller_step(a, f, act) == HDC_E_STATE);
  EXPECT(has("hdc_controller_reset"));
  EXPECT(all_finite(act, AD));
  memcpy(mean, act, sizeof mean);

  /* Right after reset, a rejected observation also gives the action mean. */
  EXPECT(hdc_controller_reset(a, f) == HDC_OK);
  f[2] = NAN;
  EXPECT(hdc_controller_step(a, f, act) == HDC_E_NONFINITE);
  EXPECT(memcmp(act, mean, sizeof act) == 0);

  /* Run a while: afterwards each rejected observation holds the last returned action. */
  b = make(m, 7);
  frame(f, 0);
  EXPECT(hdc_controller_reset(b, f) == HDC_OK);
  for (t = 1; t <= 5; ++t) {
    frame(f, t);
    EXPECT(hdc_controller_step(a, f, last) == HDC_OK);
    EXPECT(hdc_controller_step(b, f, act) == HDC_OK);
  }
  {
    const float bad[] = {NAN, INFINITY, -INFINITY};
    for (i = 0; i < 3; ++i) {
      frame(f, 6);
      f[i + 3] = bad[i];
      memset(act, 0, sizeof act);
      EXPECT(hdc_controller_step(a, f, act) == HDC_E_NONFINITE);
      EXPECT(has("NaN/Inf"));
      EXPECT(memcmp(act, last, sizeof act) == 0);
      EXPECT(hdc_controller_reset(a, f) == HDC_E_NONFINITE); /* a bad reset changes nothing either */
    }
  }
  /* NULL obs is a fault like the others: INVALID_ARGUMENT, the safe action, state unchanged. */
  memset(act, 0, sizeof act);
  EXPECT_NULL_ARG(hdc_controller_step(a, NULL, act), "hdc_controller_step", "obs");
  EXPECT(memcmp(act, last, sizeof act) == 0);
  /* ... and the state is unchanged: a continues exactly like b, which saw no fault. */
  same = 1;
  for (t = 6; t < 16; ++t) {
    frame(f, t);
    EXPECT(hdc_controller_step(a, f, act) == HDC_OK);
    EXPECT(hdc_controller_step(b, f, last) == HDC_OK);
    if (memcmp(act, last, sizeof act) != 0) same = 0;
  }
  EXPECT(same);
  EXPECT(hdc_controller_faults_get(a, &faults) == HDC_OK);
  EXPECT(faults.not_primed == 1);
  EXPECT(faults.nonfinite_obs == 7); /* 1 after reset + 3 steps + 3 resets */
  EXPECT(faults.clipped_obs == 0 && faults.clipped_actions == 0 && faults.nonfinite_actions == 0);

  /* Out of range but finite (|qd| = 1e6, a goal 100 m away, 1e30): accepted, clipped to ±10
   * std, output finite and bounded (the exact act_mean ± 10 act_std bound is checked in
   * tests/unit/test_controller_faults.cpp, which can read act_std). */
  for (i = 0; i < AD; ++i) {
    lo[i] = INFINITY;
    hi[i] = -INFINITY;
  }
  {
    const float huge[] = {1e6f, -1e6f, 100.0f, -100.0f, 1e30f};
    int k;
    for (k = 0; k < 5; ++k)
      for (t = 0; t < 20; ++t) {
        frame(f, t);
        for (i = 0; i < OD; i += 1 + (k % 2)) f[i] = huge[k] * (float)(i % 3 == 0 ? 1 : -1);
        EXPECT(hdc_controller_step(a, f, act) == HDC_OK);
        EXPECT(all_finite(act, AD));
        for (i = 0; i < AD; ++i) {
          if (act[i] < lo[i]) lo[i] = act[i];
          if (act[i] > hi[i]) hi[i] = act[i];
        }
      }
  }
  EXPECT(hdc_controller_faults_get(a, &faults) == HDC_OK);
  EXPECT(faults.clipped_obs == 100);
  for (i = 0; i < AD; ++i) EXPECT(isfinite(lo[i]) && isfinite(hi[i]) && hi[i] - lo[i] < 1e3f);

  /* The clip levels are the caller's: at 1e-3 std every tick clips every observation value
   * and every action, and the actions stay in a band ~1e4 times narrower than above. */
  {
    hdc_controller_params p;
    hdc_controller* tight = NULL;
    float tlo[AD], thi[AD];
    hdc_controller_default_params(&p);
    p.obs_clip = 1e-3f;
    p.action_clip = 1e-3f;
    EXPECT(hdc_controller_create(m, &p, &tight) == HDC_OK);
    for (i = 0; i < AD; ++i) {
      tlo[i] = INFINITY;
      thi[i] = -INFINITY;
    }
    frame(f, 0);
    EXPECT(hdc_controller_reset(tight, f) == HDC_OK);
    for (t = 1; t <= 20; ++t) {
      frame(f, t);
      EXPECT(hdc_controller_step(tight, f, act) == HDC_OK);
      for (i = 0; i < AD; ++i) {
        if (act[i] < tlo[i]) tlo[i] = act[i];
        if (act[i] > thi[i]) thi[i] = act[i];
      }
    }
    EXPECT(hdc_controller_faults_get(tight, &faults) == HDC_OK);
    EXPECT(faults.clipped_obs == 21 && faults.clipped_actions == 20); /* 1 reset + 20 steps */
    for (i = 0; i < AD; ++i) EXPECT(thi[i] - tlo[i] <= 1e-3f * (hi[i] - lo[i] + 1.0f));
    hdc_controller_free(tight);
  }

  /* Sudden goal jumps: the last three values (goal-like) jump by ±100 every 5 ticks. */
  frame(f, 0);
  EXPECT(hdc_controller_reset(a, f) == HDC_OK);
  for (t = 0; t < 60; ++t) {
    frame(f, t);
    for (i = OD - 3; i < OD; ++i) f[i] += (t / 5) % 2 ? 100.0f : -100.0f;
    EXPECT(hdc_controller_step(a, f, act) == HDC_OK);
    EXPECT(all_finite(act, AD));
  }
  /* Back to normal input: normal, unclipped actions again. */
  EXPECT(hdc_controller_faults_get(a, &faults) == HDC_OK);
  {
    const uint64_t clipped = faults.clipped_obs;
    frame(f, 0);
    EXPECT(hdc_controller_reset(a, f) == HDC_OK);
    for (t = 1; t < 10; ++t) {
      frame(f, t);
      EXPECT(hdc_controller_step(a, f, act) == HDC_OK);
    }
    EXPECT(hdc_controller_faults_get(a, &faults) == HDC_OK);
    EXPECT(faults.clipped_obs == clipped);
  }

  /* Repeated resets: 2000 resets (some mid-episode) and the episode is the fresh one's. */
  hdc_controller_free(b);
  b = make(m, 11);
  episode(b, 10, want);
  hdc_controller_free(a);
  a = make(m, 11);
  for (r = 0; r < 2000; ++r) {
    frame(f, r % 17);
    EXPECT(hdc_controller_reset(a, f) == HDC_OK);
    if (r % 100 == 0) EXPECT(hdc_controller_step(a, f, act) == HDC_OK);
  }
  episode(a, 10, got);
  EXPECT(memcmp(got, want, sizeof got) == 0);
  EXPECT(all_finite(got, 10 * AD));

  /* Wrong sizes: the tiny model against the H1's 3-point builder (obs_dim 71, 19 joints). */
  {
    hdc_robot* robot = NULL;
    hdc_obs_builder* builder = NULL;
    EXPECT(hdc_robot_load(HDC_SOURCE_DIR "/robots/h1/h1.json", &robot) == HDC_OK);
    EXPECT(hdc_obs_builder_create(robot, HDC_BODIES_3POINT, &builder) == HDC_OK);
    EXPECT(hdc_model_check_obs_builder(m, builder) == HDC_E_SHAPE);
    EXPECT(has("obs_dim is 7") && has("writes 71"));
    EXPECT_NULL_ARG(hdc_model_check_obs_builder(NULL, builder), "hdc_model_check_obs_builder", "model");
    EXPECT_NULL_ARG(hdc_model_check_obs_builder(m, NULL), "hdc_model_check_obs_builder", "builder");

    /* NULL for every pointer argument of the robot / observation functions. */
    {
      hdc_robot* r2 = NULL;
      hdc_obs_builder* b2 = NULL;
      double pos[3] = {0, 0, 1}, quat[4] = {1, 0, 0, 0}, q[19] = {0}, qd[19] = {0}, gyro[3] = {0};
      double ref_pos[9] = {0}, ref_vel[9] = {0}, xyz[3 * 23];
      float obs[71];
      hdc_robot_state s;
      s.root_pos = pos;
      s.root_quat_wxyz = quat;
      s.q = q;
      s.qd = qd;
      s.imu_gyro = gyro;
      s.imu_quat_wxyz = quat;
      EXPECT_NULL_ARG(hdc_robot_load(NULL, &r2), "hdc_robot_load", "spec_json_path");
      EXPECT_NULL_ARG(hdc_robot_load(HDC_SOURCE_DIR "/robots/h1/h1.json", NULL), "hdc_robot_load", "out");
      EXPECT_NULL_ARG(hdc_robot_body_positions(NULL, HDC_BODIES_FULL, pos, quat, q, xyz), "hdc_robot_body_positions", "robot");
      EXPECT_NULL_ARG(hdc_robot_body_positions(robot, HDC_BODIES_FULL, NULL, quat, q, xyz), "hdc_robot_body_positions", "root_pos");
      EXPECT_NULL_ARG(hdc_robot_body_positions(robot, HDC_BODIES_FULL, pos, NULL, q, xyz), "hdc_robot_body_positions", "root_quat_wxyz");
      EXPECT_NULL_ARG(hdc_robot_body_positions(robot, HDC_BODIES_FULL, pos, quat, NULL, xyz), "hdc_robot_body_positions", "q");
      EXPECT_NULL_ARG(hdc_robot_body_positions(robot, HDC_BODIES_FULL, pos, quat, q, NULL), "hdc_robot_body_positions", "out_xyz");
      EXPECT(hdc_robot_num_joints(NULL) == 0 && hdc_robot_num_bodies(NULL, HDC_BODIES_FULL) == 0);
      EXPECT_NULL_ARG(hdc_obs_builder_create(NULL, HDC_BODIES_3POINT, &b2), "hdc_obs_builder_create", "robot");
      EXPECT_NULL_ARG(hdc_obs_builder_create(robot, HDC_BODIES_3POINT, NULL), "hdc_obs_builder_create", "out");
      EXPECT(hdc_obs_builder_dim(NULL) == 0);
      EXPECT(hdc_obs_builder_build(builder, &s, ref_pos, ref_vel, obs) == HDC_OK);
      EXPECT_NULL_ARG(hdc_obs_builder_build(NULL, &s, ref_pos, ref_vel, obs), "hdc_obs_builder_build", "builder");
      EXPECT_NULL_ARG(hdc_obs_builder_build(builder, NULL, ref_pos, ref_vel, obs), "hdc_obs_builder_build", "state");
      EXPECT_NULL_ARG(hdc_obs_builder_build(builder, &s, NULL, ref_vel, obs), "hdc_obs_builder_build", "ref_pos_xyz");
      EXPECT_NULL_ARG(hdc_obs_builder_build(builder, &s, ref_pos, NULL, obs), "hdc_obs_builder_build", "ref_vel_xyz");
      EXPECT_NULL_ARG(hdc_obs_builder_build(builder, &s, ref_pos, ref_vel, NULL), "hdc_obs_builder_build", "out");
      s.root_pos = NULL;
      EXPECT_NULL_ARG(hdc_obs_builder_build(builder, &s, ref_pos, ref_vel, obs), "hdc_obs_builder_build", "state->root_pos");
      s.root_pos = pos;
      s.root_quat_wxyz = NULL;
      EXPECT_NULL_ARG(hdc_obs_builder_build(builder, &s, ref_pos, ref_vel, obs), "hdc_obs_builder_build", "state->root_quat_wxyz");
      s.root_quat_wxyz = quat;
      s.q = NULL;
      EXPECT_NULL_ARG(hdc_obs_builder_build(builder, &s, ref_pos, ref_vel, obs), "hdc_obs_builder_build", "state->q");
      s.q = q;
      s.qd = NULL;
      EXPECT_NULL_ARG(hdc_obs_builder_build(builder, &s, ref_pos, ref_vel, obs), "hdc_obs_builder_build", "state->qd");
      s.qd = qd;
      s.imu_gyro = NULL;
      EXPECT_NULL_ARG(hdc_obs_builder_build(builder, &s, ref_pos, ref_vel, obs), "hdc_obs_builder_build", "state->imu_gyro");
      s.imu_gyro = gyro;
      s.imu_quat_wxyz = NULL;
      EXPECT_NULL_ARG(hdc_obs_builder_build(builder, &s, ref_pos, ref_vel, obs), "hdc_obs_builder_build", "state->imu_quat_wxyz");
      /* A goal 100 m away still gives a finite observation (the controller then clips it). */
      s.imu_quat_wxyz = quat;
      for (i = 0; i < 9; i += 3) ref_pos[i] = 100.0;
      EXPECT(hdc_obs_builder_build(builder, &s, ref_pos, ref_vel, obs) == HDC_OK);
      EXPECT(all_finite(obs, 71));
    }
    hdc_obs_builder_free(builder);
    hdc_robot_free(robot);
  }

  /* NULL for every pointer argument of the model / controller / schedule functions. */
  {
    hdc_model* m2 = NULL;
    hdc_controller* c2 = NULL;
    hdc_controller_params p;
    hdc_schedule_params sp;
    float obs[2 * OD] = {0}, noisy[4 * AD] = {0}, out[4 * AD];
    int32_t levels[4] = {2, 4, 6, 8};
    double v, c0, ct, sg;
    sp.num_levels = 8;
    sp.beta_schedule = HDC_BETA_LINEAR;
    sp.beta_start = 1e-4;
    sp.beta_end = 0.02;
    hdc_controller_default_params(NULL); /* documented no-op */
    hdc_controller_default_params(&p);
    EXPECT_NULL_ARG(hdc_schedule_alpha_bar(NULL, 1, &v), "hdc_schedule_alpha_bar", "params");
    EXPECT_NULL_ARG(hdc_schedule_alpha_bar(&sp, 1, NULL), "hdc_schedule_alpha_bar", "out");
    EXPECT_NULL_ARG(hdc_schedule_posterior(NULL, 2, 1, &c0, &ct, &sg), "hdc_schedule_posterior", "params");
    EXPECT_NULL_ARG(hdc_schedule_posterior(&sp, 2, 1, NULL, &ct, &sg), "hdc_schedule_posterior", "c_x0");
    EXPECT_NULL_ARG(hdc_schedule_posterior(&sp, 2, 1, &c0, NULL, &sg), "hdc_schedule_posterior", "c_xt");
    EXPECT_NULL_ARG(hdc_schedule_posterior(&sp, 2, 1, &c0, &ct, NULL), "hdc_schedule_posterior", "sigma");
    EXPECT_NULL_ARG(hdc_model_load(NULL, &m2), "hdc_model_load", "path");
    EXPECT_NULL_ARG(hdc_model_load(MODEL, NULL), "hdc_model_load", "out");
    EXPECT_NULL_ARG(hdc_model_info_get(NULL, &info), "hdc_model_info_get", "model");
    EXPECT_NULL_ARG(hdc_model_info_get(m, NULL), "hdc_model_info_get", "out");
    EXPECT(hdc_model_forward(m, obs, noisy, levels, out) == HDC_OK);
    EXPECT_NULL_ARG(hdc_model_forward(NULL, obs, noisy, levels, out), "hdc_model_forward", "model");
    EXPECT_NULL_ARG(hdc_model_forward(m, NULL, noisy, levels, out), "hdc_model_forward", "obs");
    EXPECT_NULL_ARG(hdc_model_forward(m, obs, NULL, levels, out), "hdc_model_forward", "noisy");
    EXPECT_NULL_ARG(hdc_model_forward(m, obs, noisy, NULL, out), "hdc_model_forward", "levels");
    EXPECT_NULL_ARG(hdc_model_forward(m, obs, noisy, levels, NULL), "hdc_model_forward", "out");
    EXPECT_NULL_ARG(hdc_controller_create(NULL, &p, &c2), "hdc_controller_create", "model");
    EXPECT_NULL_ARG(hdc_controller_create(m, &p, NULL), "hdc_controller_create", "out");
    EXPECT(hdc_controller_create(m, NULL, &c2) == HDC_OK); /* NULL params: the defaults */
    frame(f, 0);
    EXPECT_NULL_ARG(hdc_controller_reset(NULL, f), "hdc_controller_reset", "controller");
    EXPECT_NULL_ARG(hdc_controller_reset(c2, NULL), "hdc_controller_reset", "obs");
    EXPECT_NULL_ARG(hdc_controller_step(NULL, f, act), "hdc_controller_step", "controller");
    EXPECT_NULL_ARG(hdc_controller_step(c2, f, NULL), "hdc_controller_step", "action");
    EXPECT_NULL_ARG(hdc_controller_faults_get(NULL, &faults), "hdc_controller_faults_get", "controller");
    EXPECT_NULL_ARG(hdc_controller_faults_get(c2, NULL), "hdc_controller_faults_get", "out");
    hdc_controller_free(c2);
  }

  hdc_controller_free(a);
  hdc_controller_free(b);
  hdc_model_free(m);
  if (failures) fprintf(stderr, "%d failure(s)\n", failures);
  return failures ? 1 : 0;
}
