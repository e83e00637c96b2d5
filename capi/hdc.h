/* hdc.h — the C API of libhdc (C99; includes only stddef.h and stdint.h).
 *
 * Link with libhdc.so (CMake: find_package(hdc) → hdc::capi; pkg-config: hdc). Reference with
 * examples: docs/capi.md; a complete program: examples/c/hdc_c_example.c.
 *
 * Conventions
 *  - Every function that can fail returns an hdc_status (HDC_OK = 0). On failure
 *    hdc_last_error() gives a one-line message for the calling thread that names the function
 *    and the file, tensor, field or argument at fault. Nothing aborts, exits or throws across
 *    this boundary; C++ exceptions inside become statuses.
 *  - Arguments are checked: a NULL handle or pointer, an out-of-range enum or index gives
 *    HDC_E_INVALID_ARGUMENT. Pointers to arrays must hold the number of elements stated at each
 *    function; sizes cannot be checked through a pointer, so they are the caller's duty.
 *  - Objects are opaque handles made by *_load / *_create and released by the matching *_free
 *    (free(NULL) is a no-op). A create/load function sets *out to NULL before it does anything
 *    else, so *out is NULL after every failure. The caller owns each handle it got; handles
 *    that depend on another keep it alive (a controller its model, an obs builder its robot),
 *    so they may be freed in any order.
 *  - Memory: loading and creating allocate; the control-tick calls hdc_controller_reset,
 *    hdc_controller_step and hdc_obs_builder_build do no heap allocation, no locking and no I/O
 *    when they succeed (a failure may allocate while it formats its message); the rest is
 *    stated per function. Returned strings are static or per-thread, never to be freed.
 *  - Units and frames follow docs/design.md: SI units, radians, quaternions w,x,y,z, joints in
 *    the robot spec's (= URDF) order, raw (un-normalized) observations and actions.
 *
 * Thread safety
 *  - hdc_model and hdc_robot are immutable once loaded: share one across any number of threads,
 *    controllers and obs builders. The calls that take them const are thread-safe.
 *  - hdc_controller and hdc_obs_builder hold one robot's mutable state and workspace: one per
 *    robot, used by one thread at a time (no internal locking; move one between threads only
 *    with the caller's own synchronisation). Any number may share one model / robot.
 *  - Functions without a handle (version, statuses, schedule queries) are thread-safe.
 *  - hdc_last_error() is per thread: a failure on one thread never changes another's message.
 *  - hdc_log_set() installs one process-wide callback; it is called on whichever thread fails,
 *    possibly a real-time control thread (see hdc_log_fn).
 *
 * Versions and compatibility
 *  - HDC_VERSION_MAJOR/MINOR/PATCH are the version of this header, hdc_version() that of the
 *    library actually linked (the CMake project version; the build checks that they agree).
 *    The shared library's SONAME is libhdc.so.MAJOR.
 *  - Parameter and info structs only grow, and only at the end: a field is never removed,
 *    reordered or retyped. Initialize hdc_controller_params with hdc_controller_default_params()
 *    (then set the fields you need) and the input structs that have no *_default_params
 *    (hdc_schedule_params, hdc_robot_state) to all-zero (`= {0}`) first: a field added later
 *    to those means "as before" when it is 0. Code written that way keeps compiling and keeps
 *    its meaning when a struct grows. A struct grows only with a new MAJOR version (a new
 *    SONAME), because a program built against the smaller struct cannot pass or receive the
 *    larger one.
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

/* The version of this header; equal to CMakeLists.txt's project(VERSION) (checked at configure
 * time by cmake/hdc_version.cmake and at compile time against hdc/version.h). */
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

/* "MAJOR.MINOR.PATCH" of the library actually linked (static string; compare it with the
 * HDC_VERSION_* macros of the header you compiled with). Never fails. */
HDC_API const char* hdc_version(void);
/* A static description of a status ("ok", "invalid argument", ...; "unknown status" for a value
 * outside hdc_status). Never fails. */
HDC_API const char* hdc_status_str(hdc_status s);
/* Size of the per-thread message buffer of hdc_last_error(), terminating NUL included. */
#define HDC_ERROR_MAX 512
/* Message of this thread's last failed call ("" if none yet); successful calls leave it as it
 * was. Stored in a fixed per-thread buffer (at most HDC_ERROR_MAX - 1 bytes, truncated), so
 * recording it never allocates; the pointer stays valid for the thread's lifetime and the text
 * until that thread's next failing call. Never fails. */
HDC_API const char* hdc_last_error(void);

/* ---- shipped data ------------------------------------------------------------------- */

/* Finds a file of the data libhdc ships, `relative` to the data folder ("robots/h1/h1.json",
 * "weights/h1-full.safetensors"), in the first of: the folder named by the environment variable
 * HDC_DATA_DIR, the installed <prefix>/share/hdc found relative to libhdc.so (so a moved prefix
 * finds its own), the source tree the library was built from. Writes the path, NUL-terminated,
 * to out[0 .. out_size). HDC_E_IO when no folder has it (the message names every place looked),
 * HDC_E_INVALID_ARGUMENT for NULL arguments or when out_size is too small (the message gives the
 * size needed). */
HDC_API hdc_status hdc_data_path(const char* relative, char* out, size_t out_size);

/* ---- logging ------------------------------------------------------------------------ */

typedef enum { HDC_LOG_ERROR = 0, HDC_LOG_WARNING = 1, HDC_LOG_INFO = 2 } hdc_log_level;
/* Receives every failed call's message (level HDC_LOG_ERROR; the same text hdc_last_error()
 * then returns) and the library's warnings (HDC_LOG_WARNING; this version emits none yet;
 * HDC_LOG_INFO is reserved). Rules for the callback:
 *  - it is called on the thread that failed, possibly several threads at once, and possibly a
 *    control thread inside hdc_controller_step: a callback used there must itself be
 *    thread-safe and real-time safe (no blocking I/O, locks or allocation; e.g. push into a
 *    lock-free queue drained by a logging thread);
 *  - `message` is valid only during the call (copy it to keep it);
 *  - it must not call back into libhdc (a failing call from inside would recurse).
 * Without a callback libhdc prints nothing (only urdfdom, parsing a URDF in hdc_robot_load,
 * writes its own parse errors to stderr). */
typedef void (*hdc_log_fn)(hdc_log_level level, const char* message, void* user_data);
/* Installs (or, with NULL, removes) the process-wide log callback and the user_data passed to
 * it. Lock-free. Install it before control threads start and remove it after they stop: a
 * change racing with a failure on another thread may drop that message or pass it to the
 * previous callback. Never fails. */
HDC_API void hdc_log_set(hdc_log_fn callback, void* user_data);

/* ---- noise schedule ---------------------------------------------------------------- */

typedef enum { HDC_BETA_LINEAR = 0, HDC_BETA_SQUAREDCOS_CAP_V2 = 1 } hdc_beta_schedule;

/* The schedule of docs/design.md "Noise schedule" (initialize with = {0}, then set the fields). */
typedef struct {
  int32_t num_levels;              /* N, 1 <= N <= 100000 */
  hdc_beta_schedule beta_schedule;
  double beta_start, beta_end;     /* linear only: 0 < beta_start <= beta_end < 1 */
} hdc_schedule_params;

/* The schedule queries build the β table on each call (they allocate; not for a control tick)
 * and are thread-safe. Statuses: HDC_E_INVALID_ARGUMENT for a NULL pointer, invalid params
 * (message names the field) or a level outside the range. */

/* *out = ᾱ_level for 0 <= level <= N (ᾱ_0 = 1). */
HDC_API hdc_status hdc_schedule_alpha_bar(const hdc_schedule_params* params, int32_t level, double* out);

/* DDPM posterior of the jump from -> to (0 <= to < from <= N):
 * x_to = c_x0 x̂_0 + c_xt x_from + sigma z; to = 0 gives c_x0 = 1, c_xt = 0, sigma = 0. */
HDC_API hdc_status hdc_schedule_posterior(const hdc_schedule_params* params, int32_t from, int32_t to,
                                          double* c_x0, double* c_xt, double* sigma);

/* ---- model and streaming controller ----------------------------------------------- */

/* A loaded HDC model (.safetensors with hdc.config, docs/design.md). Immutable: share one across
 * threads and controllers. */
typedef struct hdc_model hdc_model;

/* What a model is (hdc.config "model", "schedule", "inference"); an output struct. The robot and
 * observation it was trained for: the "model metadata" queries below (hdc_model_goal, ...). */
typedef struct {
  int32_t obs_dim, action_dim, obs_horizon, action_horizon; /* obs_dim values per frame, T_o, T_a
                                                             * (1 for an MLP: one action per tick) */
  int32_t num_levels, evals_per_tick;                       /* N, E (streaming; 0 for the other
                                                             * samplers and for an MLP, whose N is 0 too) */
  int64_t num_params;                                       /* network parameters (not norm.*) */
} hdc_model_info;

/* Loads and checks the file completely (tensor names, shapes, dtypes, config keys, finite
 * values) and allocates the model; *out = the new model, NULL on failure. Statuses: HDC_E_IO
 * (cannot open / read), HDC_E_FORMAT (not safetensors, bad or missing hdc.config),
 * HDC_E_SHAPE (a tensor's shape disagrees with the config), HDC_E_NONFINITE (a weight is
 * NaN/Inf), HDC_E_INVALID_ARGUMENT (NULL path or out, invalid config values); the message
 * names the file and the tensor or field. */
HDC_API hdc_status hdc_model_load(const char* path, hdc_model** out);
/* Releases the caller's reference; the memory goes when the last controller using it is freed
 * too. NULL is fine. */
HDC_API void hdc_model_free(hdc_model* model);
/* Fills *out. HDC_E_INVALID_ARGUMENT for a NULL pointer. No allocation; thread-safe. */
HDC_API hdc_status hdc_model_info_get(const hdc_model* model, hdc_model_info* out);
/* The raw network in normalized space: obs [T_o*obs_dim] (oldest first), noisy
 * [T_a*action_dim], levels [T_a] each in [0, num_levels]; writes the prediction (x0 or
 * epsilon, as the model was trained) to out [T_a*action_dim]. For tests, tools and other
 * samplers; a control loop uses hdc_controller. Thread-safe; the first call on a thread (and
 * the first after it used another model) allocates that thread's workspace, later calls do
 * not. Statuses: HDC_E_INVALID_ARGUMENT (NULL pointer, level out of range: the message names
 * the index), HDC_E_NONFINITE (a NaN/Inf in obs or noisy, or a non-finite value in the output:
 * finite inputs such as +-FLT_MAX overflow the network; out is written, the message names the
 * index), HDC_E_INTERNAL (T_a > 1024). */
HDC_API hdc_status hdc_model_forward(const hdc_model* model, const float* obs, const float* noisy,
                                     const int32_t* levels, float* out);
/* hdc_model_forward is the DiT denoiser's: for an MLP model (hdc_model_kind "mlp") it returns
 * HDC_E_INVALID_ARGUMENT and writes nothing. */

/* ---- model kind and sampler (docs/design.md, "Baselines") ---------------------------- */
/* The same hdc_controller_create / reset / step run every kind; these say which one a file is.
 * No allocation; thread-safe; HDC_E_INVALID_ARGUMENT for a NULL pointer. A returned string is
 * static (never freed; valid for the life of the process). */

/* *out = hdc.config "model.kind": "dit" (HDC's DiT denoiser, also every file without the key)
 * or "mlp" (the single-step MLP baseline). */
HDC_API hdc_status hdc_model_kind(const hdc_model* model, const char** out);
/* *out = a DiT's hdc.config "inference.sampler": "streaming" (HDC, Algorithm 1; also every file
 * without the key), "ddpm" or "ddim" (full-sequence sampling of the chunk); "" for an MLP. */
HDC_API hdc_status hdc_model_sampler(const hdc_model* model, const char** out);
/* *out = denoiser calls of one plan: E for streaming (a plan every tick), inference.steps for
 * ddpm / ddim, 0 for an MLP. */
HDC_API hdc_status hdc_model_calls_per_plan(const hdc_model* model, int32_t* out);
/* *out = actions executed per plan before re-planning: inference.execute for ddpm / ddim (1 =
 * re-plan every tick, T_a = run the chunk open loop); 1 for streaming and for an MLP. The
 * mean denoiser calls per tick is hdc_model_calls_per_plan / hdc_model_execute. */
HDC_API hdc_status hdc_model_execute(const hdc_model* model, int32_t* out);

/* One robot's streaming state (observation history, rolling action buffer, workspace; docs/design.md
 * "Streaming inference"). One per robot, used by one thread at a time; any number may use one
 * model. */
typedef struct hdc_controller hdc_controller;

/* Controller settings. Initialize with hdc_controller_default_params(), then set fields: that
 * keeps code correct when the struct grows (see "Versions and compatibility"). */
typedef struct {
  uint64_t seed;          /* sampling noise seed (the buffer is re-seeded at every reset); default 0.
                           * Unused by a model whose hdc.config inference.sampling is "deterministic". */
  int32_t evals_per_tick; /* E, must divide N / T_a; 0 (default) = the model's inference.evals_per_tick.
                           * Streaming models only: must be 0 for a ddpm / ddim or MLP model. */
  /* Out-of-range input bounds, in standard deviations of the training data (> 0; default 10):
   * normalized observation values are clipped to ±obs_clip, returned actions to
   * act_mean ± action_clip·act_std (counted in hdc_controller_faults). */
  float obs_clip;
  float action_clip;
} hdc_controller_params;

/* Writes the defaults into *params (every field, including any added later). NULL is ignored. */
HDC_API void hdc_controller_default_params(hdc_controller_params* params);
/* Allocates a controller (workspace, history, buffer) for model; params may be NULL (the
 * defaults). *out = the new controller, NULL on failure. The controller keeps the model
 * alive. Works for every model kind (hdc_model_kind). HDC_E_INVALID_ARGUMENT for a NULL
 * model/out, an evals_per_tick that is negative or does not divide N / T_a (or is non-zero
 * for a model that is not streaming), or an obs_clip / action_clip that is not > 0. Thread-safe with
 * respect to the shared model. */
HDC_API hdc_status hdc_controller_create(const hdc_model* model, const hdc_controller_params* params,
                                         hdc_controller** out);
HDC_API void hdc_controller_free(hdc_controller* controller); /* NULL is fine */
/* Starts an episode: fills the observation history with obs (raw, obs_dim floats), re-seeds the
 * noise with params.seed and primes the action buffer. No heap allocation; many resets in a
 * row are fine (the episode is bit-identical to a fresh controller's with the same seed).
 * Statuses: HDC_E_INVALID_ARGUMENT (NULL), HDC_E_NONFINITE (a NaN/Inf in obs; the controller
 * is left as it was). */
HDC_API hdc_status hdc_controller_reset(hdc_controller* controller, const float* obs);
/* One control tick: raw obs (obs_dim) in, raw joint targets (action_dim) out. No heap
 * allocation, locking or I/O, on success and on every fault path.
 * Faults (docs/reliability.md): whenever controller and action are non-NULL, action receives
 * finite targets whatever the status — on a fault the "safe action": the last action
 * returned, or, after a reset and before the first successful step, the model's action mean
 * (norm.act_mean). The adapter decides what to do with it (hold it, or damp the motors).
 *   HDC_E_NONFINITE         obs has a NaN/Inf (or a value whose normalization overflows);
 *                           the controller state is unchanged: the next good obs continues
 *   HDC_E_STATE             before the first reset (or after HDC_E_INTERNAL)
 *   HDC_E_INTERNAL          the network produced a non-finite value: reset before stepping on
 *   HDC_E_INVALID_ARGUMENT  a NULL argument (the message names it)
 * Finite but out-of-range obs values (a glitching sensor, a goal 100 m away) are accepted:
 * each normalized value is clipped to ±10 std of the training data and each returned target
 * to act_mean ± 10 act_std; both are counted (hdc_controller_faults_get). */
HDC_API hdc_status hdc_controller_step(hdc_controller* controller, const float* obs, float* action);

/* Running fault totals of one controller (never reset). */
typedef struct {
  uint64_t nonfinite_obs;     /* step/reset calls that returned HDC_E_NONFINITE */
  uint64_t not_primed;        /* step calls that returned HDC_E_STATE */
  uint64_t nonfinite_actions; /* step calls that returned HDC_E_INTERNAL */
  uint64_t clipped_obs;       /* accepted step/reset calls with at least one obs value clipped */
  uint64_t clipped_actions;   /* step calls with at least one target clipped */
} hdc_controller_faults;
/* Fills *out with the totals so far. No allocation. HDC_E_INVALID_ARGUMENT for a NULL pointer. */
HDC_API hdc_status hdc_controller_faults_get(const hdc_controller* controller, hdc_controller_faults* out);
/* Totals since the controller was created: *calls = denoiser calls (network decodes), *ticks =
 * successful steps; calls / ticks is the mean denoiser calls per tick of the model's kind and
 * sampler. Either pointer may be NULL. No allocation. HDC_E_INVALID_ARGUMENT for a NULL controller. */
HDC_API hdc_status hdc_controller_denoiser_calls(const hdc_controller* controller, uint64_t* calls, uint64_t* ticks);

/* ---- robot: spec + URDF kinematics + observation ------------------------------------ */

/* A robot loaded from its spec json (robots/h1/h1.json), which names its URDF. Immutable:
 * share one across threads. Quaternions are w,x,y,z; q is in the spec's joint order. */
typedef struct hdc_robot hdc_robot;
/* The tracked body sets of docs/design.md "Conventions" (3-point: hands + head; full: 23 bodies). */
typedef enum { HDC_BODIES_3POINT = 0, HDC_BODIES_FULL = 1 } hdc_body_set;

/* Loads the spec and its URDF (path relative to the spec) and checks them against each other;
 * *out = the new robot, NULL on failure. Statuses: HDC_E_IO (a file cannot be read),
 * HDC_E_FORMAT (invalid JSON / URDF, a missing or wrong field: the message names it),
 * HDC_E_INVALID_ARGUMENT (NULL path or out). */
HDC_API hdc_status hdc_robot_load(const char* spec_json_path, hdc_robot** out);
/* Releases the caller's reference (obs builders keep the robot data alive). NULL is fine. */
HDC_API void hdc_robot_free(hdc_robot* robot);
/* Joints in the spec (19 for the H1); 0 for NULL. */
HDC_API int32_t hdc_robot_num_joints(const hdc_robot* robot);
/* Bodies in a set (3 or 23 for the H1); 0 for NULL or an unknown set. */
HDC_API int32_t hdc_robot_num_bodies(const hdc_robot* robot, hdc_body_set set);
/* World positions of a body set by forward kinematics of the root pose and q (num_joints),
 * xyz per body in docs/design.md's order into out_xyz (3 * num_bodies doubles). Thread-safe;
 * allocates a small workspace per call (a control loop should use hdc_obs_builder instead).
 * Statuses: HDC_E_INVALID_ARGUMENT (NULL pointer, unknown set, zero quaternion; a non-unit
 * quaternion is normalized), HDC_E_NONFINITE (a NaN/Inf input). */
HDC_API hdc_status hdc_robot_body_positions(const hdc_robot* robot, hdc_body_set set, const double root_pos[3],
                                            const double root_quat_wxyz[4], const double* q, double* out_xyz);

/* Robot metadata: the spec's values (the field names of robots/h1/h1.json and
 * include/hdc/robot.h). No allocation; thread-safe. A returned string belongs to the robot: it
 * stays valid until hdc_robot_free(robot) and is never to be freed; *out is NULL after a failure.
 * Arrays hold num_joints doubles in the spec's joint order. Statuses: HDC_E_INVALID_ARGUMENT for
 * a NULL pointer, an unknown set or an index out of range (the message names the argument). */

/* *out = the spec's "robot" ("unitree_h1"). */
HDC_API hdc_status hdc_robot_name(const hdc_robot* robot, const char** out);
/* *out = the spec's "control_dt", the policy period in seconds (0.02 for the H1: 50 Hz). */
HDC_API hdc_status hdc_robot_control_dt(const hdc_robot* robot, double* out);
/* *out = the name of joint `joint`, 0 <= joint < hdc_robot_num_joints ("left_hip_yaw_joint" is
 * the H1's joint 0). */
HDC_API hdc_status hdc_robot_joint_name(const hdc_robot* robot, int32_t joint, const char** out);
/* The joints' limits (the spec's "lower", "upper" [rad], "velocity" |qd| [rad/s], "effort" |tau|
 * [Nm]), num_joints doubles each. */
HDC_API hdc_status hdc_robot_joint_limits(const hdc_robot* robot, double* lower, double* upper, double* velocity,
                                          double* effort);
/* The joints' PD gains ("kp", "kd" of tau = kp (a - q) - kd qd), num_joints doubles each. */
HDC_API hdc_status hdc_robot_joint_gains(const hdc_robot* robot, double* kp, double* kd);
/* The home pose: the spec's "home_root_pos" (pelvis, world), "home_root_quat_wxyz" and each
 * joint's "home" angle into q (num_joints). */
HDC_API hdc_status hdc_robot_home_pose(const hdc_robot* robot, double root_pos[3], double root_quat_wxyz[4],
                                       double* q);
/* *out = the name of body `body` of a body set, 0 <= body < hdc_robot_num_bodies(robot, set), in
 * the order of hdc_robot_body_positions and the goal arrays ("left_hand" is 3-point body 0). */
HDC_API hdc_status hdc_robot_body_name(const hdc_robot* robot, hdc_body_set set, int32_t body, const char** out);
/* *out = the spec's "imu_body", the link whose gyro and orientation hdc_robot_state's imu_*
 * fields hold ("torso_link"). */
HDC_API hdc_status hdc_robot_imu_body(const hdc_robot* robot, const char** out);

/* The measured robot state the observation is built from (see include/hdc/robot_state.h):
 * pointers to the caller's arrays, read during hdc_obs_builder_build only. */
typedef struct {
  const double* root_pos;       /* [3] pelvis origin, world */
  const double* root_quat_wxyz; /* [4] pelvis orientation, world */
  const double* q;              /* [num_joints] */
  const double* qd;             /* [num_joints] */
  const double* imu_gyro;       /* [3] angular velocity of the IMU body, in its own frame */
  const double* imu_quat_wxyz;  /* [4] IMU body orientation, world */
} hdc_robot_state;

/* Builds o_t = [s_t, g_t] exactly as the C++ hdc::ObservationBuilder (docs/design.md "Observation"):
 * s_t = q, qd, imu_gyro, gravity in the IMU frame; g_t = 9 * J goal values for the set's J
 * bodies. One builder per robot, used by one thread at a time (it holds a workspace); it keeps
 * the robot data alive, so the hdc_robot may be freed first. */
typedef struct hdc_obs_builder hdc_obs_builder;

/* Allocates a builder for the goal set; *out = the new builder, NULL on failure.
 * HDC_E_INVALID_ARGUMENT for a NULL robot/out or an unknown set. */
HDC_API hdc_status hdc_obs_builder_create(const hdc_robot* robot, hdc_body_set goal, hdc_obs_builder** out);
HDC_API void hdc_obs_builder_free(hdc_obs_builder* builder); /* NULL is fine */
/* obs_dim: 71 for 3-point, 251 for full, plus the optional terms; 0 for NULL. */
HDC_API int32_t hdc_obs_builder_dim(const hdc_obs_builder* builder);
/* J, the goal bodies that hdc_obs_builder_build's reference arrays hold: 3 or 23; 0 for NULL. */
HDC_API int32_t hdc_obs_builder_num_bodies(const hdc_obs_builder* builder);
#define HDC_OBS_TERM_LATENCY 1u     /* hdc_obs_builder_terms flags */
#define HDC_OBS_TERM_PREV_ACTION 2u
/* The optional observation terms the builder appends (see hdc_obs_builder_create_for_model),
 * as HDC_OBS_TERM_* flags: ask before feeding a term instead of probing the setters for
 * HDC_E_STATE. 0 for the plain layout or NULL. */
HDC_API uint32_t hdc_obs_builder_terms(const hdc_obs_builder* builder);
/* The builder a model was trained with: the goal set and the optional terms of its hdc.config
 * "observation" section (docs/design.md "Extensions to the contract"): "latency" appends the
 * control latency in seconds (1 value), "prev_action" the joint targets commanded at the
 * previous tick (num_joints values), in that order. The model must fit the robot (the core's
 * one model-robot check, hdc/compat.h): its hdc.config "robot", "control_hz" and "observation"
 * (goal 3point / full, joint names, body set, IMU body) match the spec, and obs_dim / action_dim
 * the observation and the joints; else HDC_E_FORMAT naming the file and the first mismatching
 * field. INVALID_ARGUMENT for NULL. */
HDC_API hdc_status hdc_obs_builder_create_for_model(const hdc_robot* robot, const hdc_model* model,
                                                    hdc_obs_builder** out);
/* The latency term's value: the robot's measured delay from observation to the target acting
 * (it starts at 0), in [0, 1] s. HDC_E_STATE if the builder has no latency term,
 * HDC_E_INVALID_ARGUMENT for NULL or a value outside [0, 1] s or NaN (the builder keeps its
 * value). No allocation. */
HDC_API hdc_status hdc_obs_builder_set_latency(hdc_obs_builder* builder, double seconds);
/* The previous-action term's value (num_joints floats, it starts at 0): call it with the
 * measured q before the reset observation and with the controller's output after every step.
 * HDC_E_STATE if the builder has no such term, HDC_E_INVALID_ARGUMENT for NULL,
 * HDC_E_NONFINITE for a NaN/Inf (the builder keeps its value). No allocation. */
HDC_API hdc_status hdc_obs_builder_set_prev_action(hdc_obs_builder* builder, const float* targets);
/* ref_pos_xyz / ref_vel_xyz: 3 * J doubles, world frame, the goal set's bodies at the time the
 * action will act (t + one control period). Writes obs_dim floats to out. No heap allocation,
 * locking or I/O. Statuses: HDC_E_INVALID_ARGUMENT (a NULL pointer, a zero quaternion),
 * HDC_E_NONFINITE (the observation would hold a NaN/Inf; out is then written anyway, so check
 * the status before using it). */
HDC_API hdc_status hdc_obs_builder_build(hdc_obs_builder* builder, const hdc_robot_state* state,
                                         const double* ref_pos_xyz, const double* ref_vel_xyz, float* out);

/* ---- model metadata: what robot and observation a model was trained for --------------- */

/* The hdc.config sections "robot", "control_hz" and "observation" (docs/design.md; the fields
 * hdc_obs_builder_create_for_model checks against the robot spec). No allocation; thread-safe.
 * A returned string belongs to the model: it stays valid until hdc_model_free(model) and is
 * never to be freed; *out is NULL after a failure. Statuses: HDC_E_INVALID_ARGUMENT for a NULL
 * pointer or an index out of range (the message names the argument); HDC_E_FORMAT where stated. */

/* *out = hdc.config "robot" ("unitree_h1"); "" if the file has none. */
HDC_API hdc_status hdc_model_robot_name(const hdc_model* model, const char** out);
/* *out = hdc.config "control_hz", the policy rate in Hz (50 for the H1 models); 0 if the file
 * has none. */
HDC_API hdc_status hdc_model_control_hz(const hdc_model* model, double* out);
/* *out = the goal set, hdc.config "observation.goal" ("3point" / "full"). HDC_E_FORMAT (naming
 * the file) if the file has no observation.goal or it is neither. */
HDC_API hdc_status hdc_model_goal(const hdc_model* model, hdc_body_set* out);
/* The joints the model observes and acts on, hdc.config "observation.joints" (19 for the H1
 * models, = action_dim); 0 for NULL, a file without the list or a list that is not strings. */
HDC_API int32_t hdc_model_num_joints(const hdc_model* model);
/* *out = the name of joint `joint` in the model's order, 0 <= joint < hdc_model_num_joints.
 * HDC_E_FORMAT (naming the file) if observation.joints is present but not a list of strings. */
HDC_API hdc_status hdc_model_joint_name(const hdc_model* model, int32_t joint, const char** out);
/* *out = the optional observation terms the model was trained with (hdc.config
 * "observation.latency" / "observation.prev_action") as HDC_OBS_TERM_* flags: what
 * hdc_obs_builder_terms returns for its hdc_obs_builder_create_for_model builder; 0 for none. */
HDC_API hdc_status hdc_model_obs_terms(const hdc_model* model, uint32_t* out);

/* The C API takes no lengths, so check once that a model fits an observation builder:
 * HDC_E_SHAPE (naming both sizes) if the model's obs_dim differs from the builder's dimension
 * or its action_dim from the robot's joint count. Do it before creating the controller. */
HDC_API hdc_status hdc_model_check_obs_builder(const hdc_model* model, const hdc_obs_builder* builder);

#ifdef __cplusplus
}
#endif

#endif /* HDC_H */
