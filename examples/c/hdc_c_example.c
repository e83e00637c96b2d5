/* hdc-c-example — a C99 control loop on libhdc's C API.
 *
 * Loads a model and the robot spec, builds observations for the model's goal set (3-point or
 * full body, as its file says) and runs the streaming controller for N ticks at the robot's
 * control rate (50 Hz for the H1) on a kinematic stand-in for the robot: the state is held at
 * the spec's home pose (no simulator) while the goal moves both hands around a circle. Joint
 * count, home pose, rate and body indices come from the library's metadata queries, not from
 * constants here. Prints the tick latency (observation + controller
 * step) p50 / max and the last action. Every call's status is checked; a failure prints one line
 * with hdc_last_error() and exits 1.
 *
 *   hdc-c-example MODEL.safetensors [--robot SPEC.json] [--ticks N] [--seed S] [--realtime]
 *
 * Without --robot the spec is robots/h1/h1.json as hdc_data_path() finds it ($HDC_DATA_DIR, the
 * installed share/hdc next to libhdc.so, the source tree).
 * --realtime sleeps to absolute deadlines one control period apart (20 ms for the H1) (clock_nanosleep, TIMER_ABSTIME) like a robot
 * loop and counts overruns; without it the ticks run back to back.
 */
#define _POSIX_C_SOURCE 200112L /* clock_gettime, clock_nanosleep */

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hdc.h"

#define CIRCLE_R 0.10  /* m, radius of the hands' circle */
#define CIRCLE_HZ 0.5  /* revolutions per second */

static const char* prog = "hdc-c-example";

/* One line with the status and the library's message (it names the function and the file,
 * tensor or argument at fault), then exit 1. */
static void die(hdc_status s) {
  fprintf(stderr, "%s: %s: %s\n", prog, hdc_status_str(s), hdc_last_error());
  exit(1);
}

#define CHECK(call)                \
  do {                             \
    hdc_status st_ = (call);       \
    if (st_ != HDC_OK) die(st_);   \
  } while (0)

static void* xcalloc(size_t n, size_t size) {
  void* p = calloc(n, size);
  if (!p) {
    fprintf(stderr, "%s: out of memory\n", prog);
    exit(1);
  }
  return p;
}

static double ts_s(const struct timespec* ts) { return (double)ts->tv_sec + 1e-9 * (double)ts->tv_nsec; }

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts_s(&ts);
}

static void advance(struct timespec* ts, double period_s) {
  ts->tv_nsec += (long)(period_s * 1e9 + 0.5);
  while (ts->tv_nsec >= 1000000000L) {
    ts->tv_nsec -= 1000000000L;
    ++ts->tv_sec;
  }
}

static int cmp_double(const void* a, const void* b) {
  const double x = *(const double*)a, y = *(const double*)b;
  return x < y ? -1 : x > y;
}

static void usage(void) {
  fprintf(stderr, "usage: %s MODEL.safetensors [--robot SPEC.json] [--ticks N] [--seed S] [--realtime]\n", prog);
  exit(2);
}

/* The goal at time t: every body at its home position except the hands (bodies hands[0] and
 * hands[1] of the goal set), which circle in the pelvis' y-z plane (opposite phases).
 * Velocities are the analytic derivatives. */
static void goal_at(double t, const double* home_xyz, int num_bodies, const int hands[2], double* pos, double* vel) {
  int b, k;
  for (b = 0; b < num_bodies; ++b) {
    for (k = 0; k < 3; ++k) {
      pos[3 * b + k] = home_xyz[3 * b + k];
      vel[3 * b + k] = 0.0;
    }
  }
  for (b = 0; b < 2; ++b) {
    const double w = 2.0 * 3.14159265358979323846 * CIRCLE_HZ;
    const double phase = w * t + (b == 0 ? 0.0 : 3.14159265358979323846);
    const int i = 3 * hands[b];
    pos[i + 1] = home_xyz[i + 1] + CIRCLE_R * cos(phase);
    pos[i + 2] = home_xyz[i + 2] + CIRCLE_R * sin(phase);
    vel[i + 1] = -CIRCLE_R * w * sin(phase);
    vel[i + 2] = CIRCLE_R * w * cos(phase);
  }
}

int main(int argc, char** argv) {
  const char* model_path = NULL;
  const char* robot_path = NULL;
  char found_robot[4096];
  long ticks = 100;
  unsigned long long seed = 1;
  int realtime = 0, i;
  hdc_model* model = NULL;
  hdc_model_info info;
  hdc_robot* robot = NULL;
  hdc_obs_builder* builder = NULL;
  hdc_controller* controller = NULL;
  hdc_controller_params params;
  hdc_body_set goal_set;
  int num_joints, num_bodies, hands[2] = {-1, -1}, has_prev_action, b;
  uint32_t terms;
  hdc_status st;
  const char *robot_name, *imu_body;
  double period, control_hz;
  float* qf; /* q as floats: the previous-action term's value at reset */
  double root_pos[3], root_quat[4], gyro[3] = {0.0, 0.0, 0.0};
  double *q, *qd, *home_xyz, *ref_pos, *ref_vel, *latency;
  float *obs, *action;
  hdc_robot_state state;
  struct timespec deadline;
  long overruns = 0;

  for (i = 1; i < argc; ++i) {
    const char* a = argv[i];
    char* end = NULL;
    if (strcmp(a, "--realtime") == 0) {
      realtime = 1;
    } else if (strcmp(a, "--robot") == 0 && i + 1 < argc) {
      robot_path = argv[++i];
    } else if (strcmp(a, "--ticks") == 0 && i + 1 < argc) {
      errno = 0;
      ticks = strtol(argv[++i], &end, 10);
      if (errno || *end || ticks < 1 || ticks > 10000000L) {
        fprintf(stderr, "%s: --ticks wants an integer in [1, 1e7], got '%s'\n", prog, argv[i]);
        return 2;
      }
    } else if (strcmp(a, "--seed") == 0 && i + 1 < argc) {
      errno = 0;
      seed = strtoull(argv[++i], &end, 10);
      if (errno || *end || argv[i][0] == '-') {
        fprintf(stderr, "%s: --seed wants a non-negative integer, got '%s'\n", prog, argv[i]);
        return 2;
      }
    } else if (a[0] == '-' || model_path) {
      usage();
    } else {
      model_path = a;
    }
  }
  if (!model_path) usage();
  if (!robot_path) {
    CHECK(hdc_data_path("robots/h1/h1.json", found_robot, sizeof found_robot));
    robot_path = found_robot;
  }

  CHECK(hdc_model_load(model_path, &model));
  CHECK(hdc_model_info_get(model, &info));
  CHECK(hdc_robot_load(robot_path, &robot));

  /* The observation builder the model was trained with: its goal set and optional terms. */
  st = hdc_obs_builder_create_for_model(robot, model, &builder);
  if (st != HDC_OK) {
    fprintf(stderr, "%s: %s (obs_dim %d) does not describe an H1 observation: %s\n", prog, model_path,
            (int)info.obs_dim, hdc_last_error());
    return 1;
  }
  /* What the model was trained for (create_for_model has checked it against the spec): its
   * goal set, and the robot's name, joints, rate and home pose from the spec. */
  CHECK(hdc_model_goal(model, &goal_set));
  CHECK(hdc_model_control_hz(model, &control_hz));
  CHECK(hdc_robot_name(robot, &robot_name));
  CHECK(hdc_robot_control_dt(robot, &period));
  CHECK(hdc_robot_imu_body(robot, &imu_body));
  num_bodies = hdc_obs_builder_num_bodies(builder);
  /* the hands, found by name in the goal set (3-point: bodies 0, 1; full: 20, 21 on the H1) */
  for (b = 0; b < num_bodies; ++b) {
    const char* name;
    CHECK(hdc_robot_body_name(robot, goal_set, b, &name));
    if (strcmp(name, "left_hand") == 0) hands[0] = b;
    if (strcmp(name, "right_hand") == 0) hands[1] = b;
  }
  if (hands[0] < 0 || hands[1] < 0) {
    fprintf(stderr, "%s: %s: the goal set has no left_hand / right_hand body to move\n", prog, robot_path);
    return 1;
  }
  /* A model with the latency term needs the robot's measured control latency (here 20 ms). */
  terms = hdc_obs_builder_terms(builder);
  if (terms & HDC_OBS_TERM_LATENCY) CHECK(hdc_obs_builder_set_latency(builder, 0.02));
  num_joints = hdc_robot_num_joints(robot);
  if (info.action_dim != num_joints) {
    fprintf(stderr, "%s: %s has %d actions but %s has %d joints\n", prog, model_path, (int)info.action_dim,
            robot_path, num_joints);
    return 1;
  }
  if (hdc_obs_builder_dim(builder) != info.obs_dim) {
    fprintf(stderr, "%s: the observation has %d values, the model wants %d\n", prog, (int)hdc_obs_builder_dim(builder),
            (int)info.obs_dim);
    return 1;
  }

  hdc_controller_default_params(&params); /* the documented way: future fields get defaults */
  params.seed = (uint64_t)seed;
  CHECK(hdc_controller_create(model, &params, &controller));

  /* The stand-in state: the spec's home pose (H1: pelvis upright at z = 0.98, hip_pitch -0.4,
   * knee 0.8, ankle -0.4 on both legs, torso and arms 0), at rest. The IMU body is given the
   * pelvis' orientation: true at the H1's home pose, where the torso joint is 0. */
  q = xcalloc((size_t)num_joints, sizeof(double));
  qd = xcalloc((size_t)num_joints, sizeof(double));
  qf = xcalloc((size_t)num_joints, sizeof(float));
  CHECK(hdc_robot_home_pose(robot, root_pos, root_quat, q));
  /* A model with the prev_action term sees the measured q before the first step, then each
   * step's output. */
  for (i = 0; i < num_joints; ++i) qf[i] = (float)q[i];
  has_prev_action = (terms & HDC_OBS_TERM_PREV_ACTION) != 0;
  if (has_prev_action) CHECK(hdc_obs_builder_set_prev_action(builder, qf));
  state.root_pos = root_pos;
  state.root_quat_wxyz = root_quat;
  state.q = q;
  state.qd = qd;
  state.imu_gyro = gyro;
  state.imu_quat_wxyz = root_quat;

  home_xyz = xcalloc((size_t)(3 * num_bodies), sizeof(double));
  ref_pos = xcalloc((size_t)(3 * num_bodies), sizeof(double));
  ref_vel = xcalloc((size_t)(3 * num_bodies), sizeof(double));
  latency = xcalloc((size_t)ticks, sizeof(double));
  obs = xcalloc((size_t)info.obs_dim, sizeof(float));
  action = xcalloc((size_t)info.action_dim, sizeof(float));
  CHECK(hdc_robot_body_positions(robot, goal_set, root_pos, root_quat, q, home_xyz));

  clock_gettime(CLOCK_MONOTONIC, &deadline);
  for (i = 0; i < ticks; ++i) {
    const double t = period * i, t0 = now_s();
    /* the goal for the time the action will act: one control period ahead */
    goal_at(t + period, home_xyz, num_bodies, hands, ref_pos, ref_vel);
    CHECK(hdc_obs_builder_build(builder, &state, ref_pos, ref_vel, obs));
    if (i == 0) CHECK(hdc_controller_reset(controller, obs));
    CHECK(hdc_controller_step(controller, obs, action));
    if (has_prev_action) CHECK(hdc_obs_builder_set_prev_action(builder, action)); /* the next tick sees it */
    latency[i] = now_s() - t0;
    if (realtime) {
      advance(&deadline, period);
      if (now_s() > ts_s(&deadline)) {
        /* late: the next deadline on the control period's grid that is in the future (no catch-up burst) */
        ++overruns;
        while (now_s() > ts_s(&deadline)) advance(&deadline, period);
      }
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, NULL) == EINTR) {
      }
    }
  }

  qsort(latency, (size_t)ticks, sizeof(double), cmp_double);
  printf("model %s: obs_dim %d, action_dim %d, %lld parameters, %s goals, %g Hz\n", model_path, (int)info.obs_dim,
         (int)info.action_dim, (long long)info.num_params, goal_set == HDC_BODIES_3POINT ? "3point" : "full",
         control_hz);
  printf("robot %s (%s): %d joints, control_dt %g s, IMU body %s\n", robot_name, robot_path, num_joints, period, imu_body);
  printf("ticks %ld", ticks);
  if (realtime) printf(" (realtime %g Hz)", 1.0 / period);
  printf(", tick latency p50 %.1f us, max %.1f us", 1e6 * latency[ticks / 2], 1e6 * latency[ticks - 1]);
  if (realtime) printf(", overruns %ld", overruns);
  printf("\nlast action:");
  for (i = 0; i < info.action_dim; ++i) printf(" %.9g", (double)action[i]); /* %.9g round-trips a float */
  printf("\n");
  for (i = 0; i < info.action_dim; ++i) {
    if (!isfinite(action[i])) {
      fprintf(stderr, "%s: action %d is not finite\n", prog, i);
      return 1;
    }
  }

  free(action);
  free(obs);
  free(latency);
  free(ref_vel);
  free(ref_pos);
  free(home_xyz);
  free(qf);
  free(qd);
  free(q);
  hdc_controller_free(controller);
  hdc_obs_builder_free(builder);
  hdc_robot_free(robot);
  hdc_model_free(model);
  return 0;
}
