/* hdc.h — the C API of libhdc (C99; includes only stddef.h and stdint.h).
 *
 * Conventions
 *  - Every function that can fail returns an hdc_status; on failure hdc_last_error() gives
 *    a message for the calling thread (valid until that thread's next failing call).
 *  - Objects are opaque handles with create/free pairs; free(NULL) is a no-op.
 *  - Nothing aborts, exits or throws across this boundary.
 *  - Thread safety: functions without a handle are thread-safe. (Model/controller rules are
 *    stated with those types.)
 */
#ifndef HDC_H
#define HDC_H

#include <stddef.h>
#include <stdint.h>

#if defined(_WIN32)
#define HDC_API __declspec(dllexport)
#else
#define HDC_API __attribute__((visibility("default")))
#endif

#define HDC_VERSION_MAJOR 0
#define HDC_VERSION_MINOR 1
#define HDC_VERSION_PATCH 0

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
  HDC_OK = 0,
  HDC_E_INVALID_ARGUMENT,
  HDC_E_IO,
  HDC_E_FORMAT,
  HDC_E_SHAPE,
  HDC_E_NONFINITE,
  HDC_E_STATE,
  HDC_E_INTERNAL
} hdc_status;

/* "MAJOR.MINOR.PATCH" of the library actually linked. */
HDC_API const char* hdc_version(void);
/* A static description of a status ("ok", "invalid argument", ...). */
HDC_API const char* hdc_status_str(hdc_status s);
/* Message of this thread's last failed call ("" if none). Stored in a fixed per-thread
 * buffer (at most HDC_ERROR_MAX - 1 bytes, truncated): recording it never allocates. */
#define HDC_ERROR_MAX 512
HDC_API const char* hdc_last_error(void);

/* ---- logging ------------------------------------------------------------------------ */

typedef enum { HDC_LOG_ERROR = 0, HDC_LOG_WARNING = 1, HDC_LOG_INFO = 2 } hdc_log_level;
/* Receives every failed call's message (level HDC_LOG_ERROR) and the library's warnings.
 * Called on the thread that failed — possibly a control thread in hdc_controller_step — so
 * a callback used there must itself be real-time safe. `message` is valid during the call. */
typedef void (*hdc_log_fn)(hdc_log_level level, const char* message, void* user_data);
/* Installs (or, with NULL, removes) the process-wide log callback. Lock-free; install it
 * before control threads start (a call racing with a failure may drop that message). */
HDC_API void hdc_log_set(hdc_log_fn callback, void* user_data);

/* ---- noise schedule ---------------------------------------------------------------- */

typedef enum { HDC_BETA_LINEAR = 0, HDC_BETA_SQUAREDCOS_CAP_V2 = 1 } hdc_beta_schedule;

typedef struct {
  int32_t num_levels;              /* N >= 1 */
  hdc_beta_schedule beta_schedule;
  double beta_start, beta_end;     /* linear only: 0 < beta_start <= beta_end < 1 */
} hdc_schedule_params;

/* ᾱ_level for 0 <= level <= N (ᾱ_0 = 1). */
HDC_API hdc_status hdc_schedule_alpha_bar(const hdc_schedule_params* params, int32_t level, double* out);

/* DDPM posterior of the jump from -> to (0 <= to < from <= N):
 * x_to = c_x0 x̂_0 + c_xt x_from + sigma z. */
HDC_API hdc_status hdc_schedule_posterior(const hdc_schedule_params* params, int32_t from, int32_t to,
                                          double* c_x0, double* c_xt, double* sigma);

/* ---- model and streaming controller ----------------------------------------------- */

/* A loaded HDC model (.safetensors with hdc.config, DESIGN.md). Immutable: share one across
 * threads and controllers. Loading checks the file completely (HDC_E_IO, HDC_E_FORMAT,
 * HDC_E_SHAPE, HDC_E_NONFINITE with a message naming the tensor or field). */
typedef struct hdc_model hdc_model;

typedef struct {
  int32_t obs_dim, action_dim, obs_horizon, action_horizon, num_levels, evals_per_tick;
  int64_t num_params;
} hdc_model_info;

HDC_API hdc_status hdc_model_load(const char* path, hdc_model** out);
HDC_API void hdc_model_free(hdc_model* model); /* NULL is fine; controllers keep their model alive */
HDC_API hdc_status hdc_model_info_get(const hdc_model* model, hdc_model_info* out);
/* The raw network in normalized space: obs [T_o*obs_dim] (oldest first), noisy
 * [T_a*action_dim], levels [T_a] each in [0, num_levels]; writes the prediction (x0 or
 * epsilon, as the model was trained) to out [T_a*action_dim]. Thread-safe; the first call on
 * a thread allocates that thread's workspace. HDC_E_NONFINITE for a non-finite input. */
HDC_API hdc_status hdc_model_forward(const hdc_model* model, const float* obs, const float* noisy,
                                     const int32_t* levels, float* out);

/* One robot's streaming state (observation history, rolling action buffer, workspace).
 * Not shared between threads; any number may use one model. */
typedef struct hdc_controller hdc_controller;

typedef struct {
  uint64_t seed;          /* sampling noise seed (the buffer is re-seeded at every reset) */
  int32_t evals_per_tick; /* E; 0 = the model's inference.evals_per_tick */
} hdc_controller_params;

HDC_API void hdc_controller_default_params(hdc_controller_params* params);
/* params may be NULL (defaults). */
HDC_API hdc_status hdc_controller_create(const hdc_model* model, const hdc_controller_params* params,
                                         hdc_controller** out);
HDC_API void hdc_controller_free(hdc_controller* controller); /* NULL is fine */
/* Fills the observation history with obs (raw, obs_dim floats) and primes the action buffer. */
HDC_API hdc_status hdc_controller_reset(hdc_controller* controller, const float* obs);
/* One control tick: raw obs (obs_dim) in, raw joint targets (action_dim) out. No heap
 * allocation, locking or I/O on success. HDC_E_NONFINITE for a non-finite obs (state
 * unchanged), HDC_E_STATE before the first reset. */
HDC_API hdc_status hdc_controller_step(hdc_controller* controller, const float* obs, float* action);

/* ---- robot: spec + URDF kinematics + observation ------------------------------------ */

/* A robot loaded from its spec json (robots/h1/h1.json), which names its URDF. Immutable:
 * share one across threads. Quaternions are w,x,y,z; q is in the spec's joint order. */
typedef struct hdc_robot hdc_robot;
typedef enum { HDC_BODIES_3POINT = 0, HDC_BODIES_FULL = 1 } hdc_body_set;

HDC_API hdc_status hdc_robot_load(const char* spec_json_path, hdc_robot** out);
HDC_API void hdc_robot_free(hdc_robot* robot); /* NULL is fine */
/* 0 for NULL. */
HDC_API int32_t hdc_robot_num_joints(const hdc_robot* robot);
/* Bodies in a set (3 or 23 for the H1); 0 for NULL or an unknown set. */
HDC_API int32_t hdc_robot_num_bodies(const hdc_robot* robot, hdc_body_set set);
/* World positions of a body set by forward kinematics, xyz per body in DESIGN.md's order
 * (3 * num_bodies doubles). Thread-safe; allocates a small workspace per call (a control loop
 * should use hdc_obs_builder instead). HDC_E_NONFINITE for a non-finite input, HDC_E_INVALID_ARGUMENT
 * for a zero quaternion. */
HDC_API hdc_status hdc_robot_body_positions(const hdc_robot* robot, hdc_body_set set, const double root_pos[3],
                                            const double root_quat_wxyz[4], const double* q, double* out_xyz);

/* The measured robot state the observation is built from (see include/hdc/robot_state.h). */
typedef struct {
  const double* root_pos;       /* [3] pelvis origin, world */
  const double* root_quat_wxyz; /* [4] pelvis orientation, world */
  const double* q;              /* [num_joints] */
  const double* qd;             /* [num_joints] */
  const double* imu_gyro;       /* [3] angular velocity of the IMU body, in its own frame */
  const double* imu_quat_wxyz;  /* [4] IMU body orientation, world */
} hdc_robot_state;

/* Builds o_t = [s_t, g_t] exactly as the C++ hdc::ObservationBuilder (DESIGN.md "Observation"):
 * s_t = q, qd, imu_gyro, gravity in the IMU frame; g_t = 9 * J goal values for the set's J
 * bodies. One builder per robot and thread (it holds a workspace); it keeps the robot data
 * alive, so the hdc_robot may be freed first. */
typedef struct hdc_obs_builder hdc_obs_builder;

HDC_API hdc_status hdc_obs_builder_create(const hdc_robot* robot, hdc_body_set goal, hdc_obs_builder** out);
HDC_API void hdc_obs_builder_free(hdc_obs_builder* builder); /* NULL is fine */
/* obs_dim: 71 for 3-point, 251 for full; 0 for NULL. */
HDC_API int32_t hdc_obs_builder_dim(const hdc_obs_builder* builder);
/* ref_pos_xyz / ref_vel_xyz: 3 * J doubles, world frame, the goal set's bodies at the time the
 * action will act (t + one control period). Writes obs_dim floats to out. No heap allocation.
 * HDC_E_NONFINITE if the observation would hold a NaN/Inf (out is then written anyway). */
HDC_API hdc_status hdc_obs_builder_build(hdc_obs_builder* builder, const hdc_robot_state* state,
                                         const double* ref_pos_xyz, const double* ref_vel_xyz, float* out);

#ifdef __cplusplus
}
#endif

#endif /* HDC_H */
