"""hdc — Python binding of libhdc's C API (capi/hdc.h) through ctypes; no compiled extension.

    import hdc
    with hdc.Model("weights/h1-3point.safetensors") as model, \\
         hdc.Robot("robots/h1/h1.json") as robot, \\
         hdc.ObsBuilder(robot, model=model) as builder, \\
         hdc.Controller(model, seed=1) as ctl:
        if builder.has_latency:         # the shipped models carry the robot's control latency (s)
            builder.set_latency(0.02)
        obs = builder.build(root_pos, root_quat_wxyz, q, qd, imu_gyro, imu_quat_wxyz, ref_pos, ref_vel)
        ctl.reset(obs)
        action = ctl.step(obs)          # float32 [action_dim] joint targets

The library is found through the HDC_LIBRARY environment variable (a path to libhdc.so), else,
for the copy that `cmake --install` puts in <prefix>/lib/python3/dist-packages (HDC_PYTHON_INSTALL_DIR),
in the installed library folder, else in the repository's build/ folder next to this file, else by
ctypes.util.find_library("hdc") (a libhdc on the loader's path). Arrays go in as numpy arrays (converted to contiguous float32 / float64
when they are not already; sizes are checked here, before the call) and come out as new numpy
arrays. Every non-OK status raises an hdc.Error subclass carrying .status and .message (the
library's hdc_last_error text). Threads: the C API's rules hold (a Model or Robot may be shared;
one Controller / ObsBuilder per thread); ctypes releases the GIL during each call.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import os
from typing import Callable, Optional, Sequence, Tuple, Union

import numpy as np

# ---- statuses and errors -----------------------------------------------------------------------

OK, E_INVALID_ARGUMENT, E_IO, E_FORMAT, E_SHAPE, E_NONFINITE, E_STATE, E_INTERNAL = range(8)


class Error(Exception):
    """A failed libhdc call: .status (the hdc_status value) and .message (hdc_last_error())."""

    def __init__(self, status: int, message: str) -> None:
        super().__init__(message)
        self.status = status
        self.message = message


class InvalidArgumentError(Error, ValueError):
    pass


class IoError(Error, OSError):
    pass


class FormatError(Error, ValueError):
    pass


class ShapeError(Error, ValueError):
    pass


class NonFiniteError(Error, ValueError):
    pass


class StateError(Error, RuntimeError):
    pass


class InternalError(Error, RuntimeError):
    pass


_ERRORS = {E_INVALID_ARGUMENT: InvalidArgumentError, E_IO: IoError, E_FORMAT: FormatError, E_SHAPE: ShapeError,
           E_NONFINITE: NonFiniteError, E_STATE: StateError, E_INTERNAL: InternalError}

# ---- the library -------------------------------------------------------------------------------


# In the copy that `cmake --install` writes (cmake/install.cmake): the installed libhdc's folder
# relative to this file's. None in the source tree.
_INSTALLED_LIBDIR = None


def _find_library() -> str:
    env = os.environ.get("HDC_LIBRARY")
    if env:
        if not os.path.isfile(env):
            raise OSError(f"HDC_LIBRARY={env} is not a file")
        return env
    here = os.path.dirname(os.path.abspath(__file__))
    if _INSTALLED_LIBDIR is not None:
        for name in ("libhdc.so.0", "libhdc.so"):
            installed = os.path.normpath(os.path.join(here, _INSTALLED_LIBDIR, name))
            if os.path.isfile(installed):
                return installed
    local = os.path.join(here, "..", "..", "build", "libhdc.so")
    if os.path.isfile(local):
        return os.path.normpath(local)
    found = ctypes.util.find_library("hdc")
    if found:
        return found
    raise OSError("libhdc.so not found: set HDC_LIBRARY to its path, build the repository into build/, "
                  "or install libhdc")


_lib = ctypes.CDLL(_find_library())
_status = ctypes.c_int  # hdc_status (a C enum: int)
_f32p = ctypes.POINTER(ctypes.c_float)
_f64p = ctypes.POINTER(ctypes.c_double)
_i32p = ctypes.POINTER(ctypes.c_int32)
_vp = ctypes.c_void_p


class _ModelInfo(ctypes.Structure):
    _fields_ = [("obs_dim", ctypes.c_int32), ("action_dim", ctypes.c_int32), ("obs_horizon", ctypes.c_int32),
                ("action_horizon", ctypes.c_int32), ("num_levels", ctypes.c_int32), ("evals_per_tick", ctypes.c_int32),
                ("num_params", ctypes.c_int64)]


class _ControllerParams(ctypes.Structure):
    _fields_ = [("seed", ctypes.c_uint64), ("evals_per_tick", ctypes.c_int32), ("obs_clip", ctypes.c_float),
                ("action_clip", ctypes.c_float)]


class _ControllerFaults(ctypes.Structure):
    _fields_ = [(n, ctypes.c_uint64) for n in ("nonfinite_obs", "not_primed", "nonfinite_actions", "clipped_obs",
                                                "clipped_actions")]


class _ScheduleParams(ctypes.Structure):
    _fields_ = [("num_levels", ctypes.c_int32), ("beta_schedule", ctypes.c_int), ("beta_start", ctypes.c_double),
                ("beta_end", ctypes.c_double)]


class _RobotState(ctypes.Structure):
    _fields_ = [(n, _f64p) for n in ("root_pos", "root_quat_wxyz", "q", "qd", "imu_gyro", "imu_quat_wxyz")]


# Parameter structs only grow at the end (hdc.h): hdc_controller_default_params writes into a
# buffer larger than the fields known here, so a newer library's extra fields land in it.
_PARAMS_BYTES = 256

_LOG_FN = ctypes.CFUNCTYPE(None, ctypes.c_int, ctypes.c_char_p, ctypes.c_void_p)


def _sig(name: str, restype, *argtypes) -> None:
    f = getattr(_lib, name)
    f.restype = restype
    f.argtypes = list(argtypes)


_sig("hdc_version", ctypes.c_char_p)
_sig("hdc_status_str", ctypes.c_char_p, _status)
_sig("hdc_last_error", ctypes.c_char_p)
_sig("hdc_data_path", _status, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_size_t)
_sig("hdc_log_set", None, _LOG_FN, _vp)
_sig("hdc_schedule_alpha_bar", _status, ctypes.POINTER(_ScheduleParams), ctypes.c_int32, _f64p)
_sig("hdc_schedule_posterior", _status, ctypes.POINTER(_ScheduleParams), ctypes.c_int32, ctypes.c_int32, _f64p, _f64p,
     _f64p)
_sig("hdc_model_load", _status, ctypes.c_char_p, ctypes.POINTER(_vp))
_sig("hdc_model_free", None, _vp)
_sig("hdc_model_info_get", _status, _vp, ctypes.POINTER(_ModelInfo))
_sig("hdc_model_forward", _status, _vp, _f32p, _f32p, _i32p, _f32p)
_sig("hdc_model_robot_name", _status, _vp, ctypes.POINTER(ctypes.c_char_p))
_sig("hdc_model_control_hz", _status, _vp, _f64p)
_sig("hdc_model_goal", _status, _vp, ctypes.POINTER(ctypes.c_int))
_sig("hdc_model_num_joints", ctypes.c_int32, _vp)
_sig("hdc_model_joint_name", _status, _vp, ctypes.c_int32, ctypes.POINTER(ctypes.c_char_p))
_sig("hdc_model_obs_terms", _status, _vp, ctypes.POINTER(ctypes.c_uint32))
_sig("hdc_model_kind", _status, _vp, ctypes.POINTER(ctypes.c_char_p))
_sig("hdc_model_sampler", _status, _vp, ctypes.POINTER(ctypes.c_char_p))
_sig("hdc_model_calls_per_plan", _status, _vp, ctypes.POINTER(ctypes.c_int32))
_sig("hdc_model_execute", _status, _vp, ctypes.POINTER(ctypes.c_int32))
_sig("hdc_controller_denoiser_calls", _status, _vp, ctypes.POINTER(ctypes.c_uint64), ctypes.POINTER(ctypes.c_uint64))
_sig("hdc_controller_default_params", None, _vp)
_sig("hdc_controller_create", _status, _vp, _vp, ctypes.POINTER(_vp))
_sig("hdc_controller_free", None, _vp)
_sig("hdc_controller_reset", _status, _vp, _f32p)
_sig("hdc_controller_step", _status, _vp, _f32p, _f32p)
_sig("hdc_controller_faults_get", _status, _vp, ctypes.POINTER(_ControllerFaults))
_sig("hdc_robot_load", _status, ctypes.c_char_p, ctypes.POINTER(_vp))
_sig("hdc_robot_free", None, _vp)
_sig("hdc_robot_num_joints", ctypes.c_int32, _vp)
_sig("hdc_robot_num_bodies", ctypes.c_int32, _vp, ctypes.c_int)
_sig("hdc_robot_body_positions", _status, _vp, ctypes.c_int, _f64p, _f64p, _f64p, _f64p)
_sig("hdc_robot_name", _status, _vp, ctypes.POINTER(ctypes.c_char_p))
_sig("hdc_robot_control_dt", _status, _vp, _f64p)
_sig("hdc_robot_joint_name", _status, _vp, ctypes.c_int32, ctypes.POINTER(ctypes.c_char_p))
_sig("hdc_robot_joint_limits", _status, _vp, _f64p, _f64p, _f64p, _f64p)
_sig("hdc_robot_joint_gains", _status, _vp, _f64p, _f64p)
_sig("hdc_robot_home_pose", _status, _vp, _f64p, _f64p, _f64p)
_sig("hdc_robot_body_name", _status, _vp, ctypes.c_int, ctypes.c_int32, ctypes.POINTER(ctypes.c_char_p))
_sig("hdc_robot_imu_body", _status, _vp, ctypes.POINTER(ctypes.c_char_p))
_sig("hdc_obs_builder_create", _status, _vp, ctypes.c_int, ctypes.POINTER(_vp))
_sig("hdc_obs_builder_create_for_model", _status, _vp, _vp, ctypes.POINTER(_vp))
_sig("hdc_obs_builder_set_latency", _status, _vp, ctypes.c_double)
_sig("hdc_obs_builder_set_prev_action", _status, _vp, _f32p)
_sig("hdc_obs_builder_free", None, _vp)
_sig("hdc_obs_builder_dim", ctypes.c_int32, _vp)
_sig("hdc_obs_builder_num_bodies", ctypes.c_int32, _vp)
_sig("hdc_obs_builder_terms", ctypes.c_uint32, _vp)
_sig("hdc_obs_builder_build", _status, _vp, ctypes.POINTER(_RobotState), _f64p, _f64p, _f32p)
_sig("hdc_model_check_obs_builder", _status, _vp, _vp)


def _check(status: int) -> None:
    if status != OK:
        message = _lib.hdc_last_error().decode("utf-8", "replace")
        raise _ERRORS.get(status, Error)(status, message)


def _array(x, dtype, n: int, what: str) -> np.ndarray:
    """x as a contiguous array of dtype with n values (copied only when it is not one already)."""
    a = np.ascontiguousarray(x, dtype=dtype)
    if a.size != n:
        raise ShapeError(E_SHAPE, f"{what} has {a.size} values, expected {n}")
    return a


def _ptr(a: np.ndarray, ptype):
    return a.ctypes.data_as(ptype)


def _string(fn, *args) -> str:
    """A string query (const char** out): the library's string, copied into a Python str."""
    out = ctypes.c_char_p()
    _check(fn(*args, ctypes.byref(out)))
    return out.value.decode("utf-8", "replace")


def _double(fn, *args) -> float:
    out = ctypes.c_double()
    _check(fn(*args, ctypes.byref(out)))
    return out.value


# ctypes narrows a Python int to a C integer silently (2**32 + 9 becomes 9): every integer bound
# for the C API is range-checked here first, the ValueError names the argument and the range.
INT32_MIN, INT32_MAX, UINT64_MAX = -2 ** 31, 2 ** 31 - 1, 2 ** 64 - 1


def _int_arg(value, name: str, lo: int = INT32_MIN, hi: int = INT32_MAX) -> int:
    """value as a Python int in [lo, hi]; InvalidArgumentError (a ValueError) otherwise."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise InvalidArgumentError(E_INVALID_ARGUMENT, f"{name} must be an integer in [{lo}, {hi}], got {value!r}")
    v = int(value)
    if not lo <= v <= hi:
        raise InvalidArgumentError(E_INVALID_ARGUMENT, f"{name} = {v} is outside [{lo}, {hi}]")
    return v


def _int32_array(x, n: int, name: str) -> np.ndarray:
    """x as n int32 values, each checked against the int32 range before the conversion."""
    a = np.asarray(x)
    if a.dtype == np.bool_ or not (np.issubdtype(a.dtype, np.integer) or a.dtype == object):
        raise InvalidArgumentError(E_INVALID_ARGUMENT, f"{name} must hold integers in [{INT32_MIN}, {INT32_MAX}], "
                                                       f"got dtype {a.dtype}")
    for i, v in enumerate(a.reshape(-1).tolist()):
        _int_arg(v, f"{name}[{i}]")
    return _array(a.astype(np.int64), np.int32, n, name)


def _path_arg(path, name: str) -> bytes:
    """A path as the bytes the C API gets; an embedded NUL would cut it short in C: refused."""
    b = os.fsencode(path)
    if b"\0" in b:
        raise InvalidArgumentError(E_INVALID_ARGUMENT, f"{name} contains a NUL byte: {path!r}")
    return b


def version() -> str:
    """The linked library's "MAJOR.MINOR.PATCH" (hdc_version())."""
    return _lib.hdc_version().decode()


def status_str(status: int) -> str:
    return _lib.hdc_status_str(status).decode()


def last_error() -> str:
    """This thread's last failure message (hdc_last_error())."""
    return _lib.hdc_last_error().decode("utf-8", "replace")


def data_path(relative: str) -> str:
    """The path of a file of libhdc's shipped data, e.g. data_path("robots/h1/h1.json"):
    $HDC_DATA_DIR, the installed share/hdc next to libhdc.so, then the source tree
    (hdc_data_path()). Raises IoError naming every place looked."""
    buf = ctypes.create_string_buffer(4096)
    _check(_lib.hdc_data_path(_path_arg(relative, "relative"), buf, len(buf)))
    return os.fsdecode(buf.value)


_log_keep = None  # the installed callback must outlive the C library's use of it


def log_set(callback: Optional[Callable[[int, str], None]]) -> None:
    """Installs a log callback (level, message) — every failure and warning — or removes it (None).
    It runs on the failing thread, inside the C call; install it before control threads start."""
    global _log_keep
    if callback is None:
        _lib.hdc_log_set(_LOG_FN(), None)
        _log_keep = None
        return
    fn = _LOG_FN(lambda level, message, _user: callback(level, message.decode("utf-8", "replace")))
    _lib.hdc_log_set(fn, None)
    _log_keep = fn


# ---- noise schedule ----------------------------------------------------------------------------

BETA_LINEAR, BETA_SQUAREDCOS_CAP_V2 = 0, 1


def _schedule(num_levels: int, beta_schedule: int, beta_start: float, beta_end: float) -> _ScheduleParams:
    return _ScheduleParams(_int_arg(num_levels, "num_levels"), _int_arg(beta_schedule, "beta_schedule"), beta_start,
                           beta_end)


def alpha_bar(level: int, num_levels: int, beta_schedule: int = BETA_SQUAREDCOS_CAP_V2, beta_start: float = 1e-4,
              beta_end: float = 0.02) -> float:
    out = ctypes.c_double()
    _check(_lib.hdc_schedule_alpha_bar(ctypes.byref(_schedule(num_levels, beta_schedule, beta_start, beta_end)),
                                       _int_arg(level, "level"), ctypes.byref(out)))
    return out.value


def posterior(frm: int, to: int, num_levels: int, beta_schedule: int = BETA_SQUAREDCOS_CAP_V2,
              beta_start: float = 1e-4, beta_end: float = 0.02) -> Tuple[float, float, float]:
    """(c_x0, c_xt, sigma) of the DDPM jump frm -> to."""
    c0, ct, sg = ctypes.c_double(), ctypes.c_double(), ctypes.c_double()
    _check(_lib.hdc_schedule_posterior(ctypes.byref(_schedule(num_levels, beta_schedule, beta_start, beta_end)),
                                       _int_arg(frm, "frm"), _int_arg(to, "to"), ctypes.byref(c0), ctypes.byref(ct),
                                       ctypes.byref(sg)))
    return c0.value, ct.value, sg.value


# ---- handles -----------------------------------------------------------------------------------


class _Handle:
    """An owned C handle: close() (or leaving a with block, or garbage collection) frees it once."""

    _free = None  # the hdc_*_free function

    def __init__(self) -> None:
        self._h = _vp()

    @property
    def _handle(self) -> _vp:
        if not self._h:
            raise StateError(E_STATE, f"{type(self).__name__} is closed")
        return self._h

    def close(self) -> None:
        if getattr(self, "_h", None):
            type(self)._free(self._h)
            self._h = _vp()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:
        self.close()


class ModelInfo:
    __slots__ = ("obs_dim", "action_dim", "obs_horizon", "action_horizon", "num_levels", "evals_per_tick", "num_params")

    def __init__(self, c: _ModelInfo) -> None:
        for k in self.__slots__:
            setattr(self, k, int(getattr(c, k)))

    def __repr__(self) -> str:
        return "ModelInfo(" + ", ".join(f"{k}={getattr(self, k)}" for k in self.__slots__) + ")"


class Model(_Handle):
    """An immutable loaded model (hdc_model); share it across threads and controllers."""

    _free = _lib.hdc_model_free

    def __init__(self, path: Union[str, os.PathLike]) -> None:
        super().__init__()
        _check(_lib.hdc_model_load(_path_arg(path, "path"), ctypes.byref(self._h)))
        c = _ModelInfo()
        _check(_lib.hdc_model_info_get(self._h, ctypes.byref(c)))
        self.info = ModelInfo(c)

    def forward(self, obs, noisy, levels) -> np.ndarray:
        """The raw network in normalized space: obs [T_o, obs_dim], noisy [T_a, action_dim],
        levels [T_a] -> the prediction [T_a, action_dim] (float32)."""
        i = self.info
        o = _array(obs, np.float32, i.obs_horizon * i.obs_dim, "obs")
        x = _array(noisy, np.float32, i.action_horizon * i.action_dim, "noisy")
        lv = _int32_array(levels, i.action_horizon, "levels")
        out = np.empty((i.action_horizon, i.action_dim), np.float32)
        _check(_lib.hdc_model_forward(self._handle, _ptr(o, _f32p), _ptr(x, _f32p), _ptr(lv, _i32p), _ptr(out, _f32p)))
        return out

    # What the model was trained for (hdc.config "robot", "control_hz", "observation").
    @property
    def robot_name(self) -> str:
        """hdc.config "robot" ("unitree_h1"); "" if the file has none."""
        return _string(_lib.hdc_model_robot_name, self._handle)

    @property
    def control_hz(self) -> float:
        """hdc.config "control_hz" (50.0 for the H1 models); 0.0 if the file has none."""
        return _double(_lib.hdc_model_control_hz, self._handle)

    @property
    def goal(self) -> str:
        """The goal set, "3point" or "full" (observation.goal); FormatError if the file has none."""
        out = ctypes.c_int()
        _check(_lib.hdc_model_goal(self._handle, ctypes.byref(out)))
        return _BODY_SET_NAMES[out.value]

    @property
    def num_joints(self) -> int:
        """Joints in observation.joints (19 for the H1 models); 0 if the file has no list."""
        return int(_lib.hdc_model_num_joints(self._handle))

    def joint_name(self, joint: int) -> str:
        """Name of the model's joint `joint` (InvalidArgumentError outside [0, num_joints))."""
        return _string(_lib.hdc_model_joint_name, self._handle, _int_arg(joint, "joint"))

    @property
    def joint_names(self) -> list:
        """observation.joints: the joints in the model's order (FormatError if it is not strings)."""
        if self.num_joints == 0:  # a bad list reports itself through joint_name
            out = ctypes.c_char_p()
            st = _lib.hdc_model_joint_name(self._handle, 0, ctypes.byref(out))
            if st != E_INVALID_ARGUMENT:
                _check(st)
            return []
        return [self.joint_name(j) for j in range(self.num_joints)]

    @property
    def obs_terms(self) -> int:
        """The optional observation terms, OBS_TERM_LATENCY | OBS_TERM_PREV_ACTION flags."""
        out = ctypes.c_uint32()
        _check(_lib.hdc_model_obs_terms(self._handle, ctypes.byref(out)))
        return int(out.value)

    @property
    def kind(self) -> str:
        """hdc.config model.kind: "dit" or "mlp" (docs/design.md, "Baselines")."""
        return _string(_lib.hdc_model_kind, self._handle)

    @property
    def sampler(self) -> str:
        """A DiT's inference.sampler ("streaming", "ddpm", "ddim"); "" for an MLP."""
        return _string(_lib.hdc_model_sampler, self._handle)

    @property
    def calls_per_plan(self) -> int:
        """Denoiser calls of one plan: E (streaming), steps (ddpm / ddim), 0 (mlp)."""
        out = ctypes.c_int32()
        _check(_lib.hdc_model_calls_per_plan(self._handle, ctypes.byref(out)))
        return int(out.value)

    @property
    def execute(self) -> int:
        """Actions executed per plan: inference.execute (ddpm / ddim), 1 otherwise."""
        out = ctypes.c_int32()
        _check(_lib.hdc_model_execute(self._handle, ctypes.byref(out)))
        return int(out.value)

    def check_obs_builder(self, builder: "ObsBuilder") -> None:
        """Raises ShapeError if obs_dim differs from the builder's or action_dim from the
        robot's joint count (hdc_model_check_obs_builder)."""
        _check(_lib.hdc_model_check_obs_builder(self._handle, builder._handle))


class Controller(_Handle):
    """One robot's streaming controller (hdc_controller); use it from one thread at a time.
    It keeps its model alive, so the Model may be closed first."""

    _free = _lib.hdc_controller_free

    def __init__(self, model: Model, seed: int = 0, evals_per_tick: int = 0, obs_clip: Optional[float] = None,
                 action_clip: Optional[float] = None) -> None:
        """obs_clip / action_clip: out-of-range bounds in training-data std (None: the library's 10)."""
        super().__init__()
        buf = (ctypes.c_uint8 * _PARAMS_BYTES)()
        _lib.hdc_controller_default_params(ctypes.cast(buf, _vp))
        params = _ControllerParams.from_buffer(buf)
        params.seed = _int_arg(seed, "seed", 0, UINT64_MAX)
        params.evals_per_tick = _int_arg(evals_per_tick, "evals_per_tick", 0, INT32_MAX)
        if obs_clip is not None:
            params.obs_clip = obs_clip
        if action_clip is not None:
            params.action_clip = action_clip
        _check(_lib.hdc_controller_create(model._handle, ctypes.cast(buf, _vp), ctypes.byref(self._h)))
        self.obs_dim = model.info.obs_dim
        self.action_dim = model.info.action_dim

    def reset(self, obs) -> None:
        """Fills the observation history with obs (raw, obs_dim) and primes the action buffer."""
        o = _array(obs, np.float32, self.obs_dim, "obs")
        _check(_lib.hdc_controller_reset(self._handle, _ptr(o, _f32p)))

    def step(self, obs, out: Optional[np.ndarray] = None) -> np.ndarray:
        """One control tick: raw obs (obs_dim) -> raw joint targets (action_dim, float32).
        out: an optional contiguous float32 array of action_dim values to write into."""
        o = _array(obs, np.float32, self.obs_dim, "obs")
        if out is None:
            out = np.empty(self.action_dim, np.float32)
        elif out.dtype != np.float32 or not out.flags.c_contiguous or out.size != self.action_dim:
            raise ShapeError(E_SHAPE, f"out must be a contiguous float32 array of {self.action_dim} values")
        _check(_lib.hdc_controller_step(self._handle, _ptr(o, _f32p), _ptr(out, _f32p)))
        return out

    def denoiser_calls(self) -> tuple:
        """(denoiser calls, successful steps) since creation (hdc_controller_denoiser_calls)."""
        calls, ticks = ctypes.c_uint64(), ctypes.c_uint64()
        _check(_lib.hdc_controller_denoiser_calls(self._handle, ctypes.byref(calls), ctypes.byref(ticks)))
        return int(calls.value), int(ticks.value)

    def faults(self) -> dict:
        """Running fault totals (hdc_controller_faults_get): nonfinite_obs, not_primed,
        nonfinite_actions, clipped_obs, clipped_actions."""
        f = _ControllerFaults()
        _check(_lib.hdc_controller_faults_get(self._handle, ctypes.byref(f)))
        return {n: int(getattr(f, n)) for n, _ in f._fields_}


BODIES_3POINT, BODIES_FULL = 0, 1
OBS_TERM_LATENCY, OBS_TERM_PREV_ACTION = 1, 2  # hdc_obs_builder_terms flags
_BODY_SETS = {"3point": BODIES_3POINT, "full": BODIES_FULL, BODIES_3POINT: BODIES_3POINT, BODIES_FULL: BODIES_FULL}
_BODY_SET_NAMES = {BODIES_3POINT: "3point", BODIES_FULL: "full"}


def _body_set(goal: Union[str, int]) -> int:
    try:
        return _BODY_SETS[goal]
    except (KeyError, TypeError):
        raise InvalidArgumentError(E_INVALID_ARGUMENT, f"body set {goal!r} is not '3point' or 'full'") from None


class Robot(_Handle):
    """A robot spec + URDF kinematics (hdc_robot), immutable; share it across threads."""

    _free = _lib.hdc_robot_free

    def __init__(self, spec_json_path: Union[str, os.PathLike]) -> None:
        super().__init__()
        _check(_lib.hdc_robot_load(_path_arg(spec_json_path, "spec_json_path"), ctypes.byref(self._h)))
        self.num_joints = int(_lib.hdc_robot_num_joints(self._h))
        # The spec's metadata, read once (the robot is immutable).
        self.name = _string(_lib.hdc_robot_name, self._h)           # "unitree_h1"
        self.control_dt = _double(_lib.hdc_robot_control_dt, self._h)  # policy period, s
        self.imu_body = _string(_lib.hdc_robot_imu_body, self._h)     # "torso_link"
        self.joint_names = [self.joint_name(j) for j in range(self.num_joints)]

    def joint_name(self, joint: int) -> str:
        """Name of joint `joint` (InvalidArgumentError outside [0, num_joints))."""
        return _string(_lib.hdc_robot_joint_name, self._handle, _int_arg(joint, "joint"))

    def joint_limits(self) -> dict:
        """{"lower", "upper" [rad], "velocity" [rad/s], "effort" [Nm]}: float64 [num_joints] each."""
        out = {k: np.empty(self.num_joints, np.float64) for k in ("lower", "upper", "velocity", "effort")}
        _check(_lib.hdc_robot_joint_limits(self._handle, *(_ptr(a, _f64p) for a in out.values())))
        return out

    def joint_gains(self) -> Tuple[np.ndarray, np.ndarray]:
        """(kp, kd) of the joints' PD law, float64 [num_joints] each."""
        kp, kd = np.empty(self.num_joints, np.float64), np.empty(self.num_joints, np.float64)
        _check(_lib.hdc_robot_joint_gains(self._handle, _ptr(kp, _f64p), _ptr(kd, _f64p)))
        return kp, kd

    def home_pose(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(root_pos [3], root_quat_wxyz [4], q [num_joints]) of the spec's home pose."""
        pos, quat, q = np.empty(3), np.empty(4), np.empty(self.num_joints)
        _check(_lib.hdc_robot_home_pose(self._handle, _ptr(pos, _f64p), _ptr(quat, _f64p), _ptr(q, _f64p)))
        return pos, quat, q

    def body_name(self, body_set: Union[str, int], body: int) -> str:
        """Name of body `body` of a body set, in body_positions' order."""
        return _string(_lib.hdc_robot_body_name, self._handle, _body_set(body_set), _int_arg(body, "body"))

    def body_names(self, body_set: Union[str, int]) -> list:
        return [self.body_name(body_set, b) for b in range(self.num_bodies(body_set))]

    def num_bodies(self, body_set: Union[str, int]) -> int:
        return int(_lib.hdc_robot_num_bodies(self._handle, _body_set(body_set)))

    def body_positions(self, body_set: Union[str, int], root_pos, root_quat_wxyz, q) -> np.ndarray:
        """World positions [J, 3] of a body set by forward kinematics (docs/design.md's body order)."""
        s = _body_set(body_set)
        p = _array(root_pos, np.float64, 3, "root_pos")
        r = _array(root_quat_wxyz, np.float64, 4, "root_quat_wxyz")
        qq = _array(q, np.float64, self.num_joints, "q")
        out = np.empty((self.num_bodies(s), 3), np.float64)
        _check(_lib.hdc_robot_body_positions(self._handle, s, _ptr(p, _f64p), _ptr(r, _f64p), _ptr(qq, _f64p),
                                             _ptr(out, _f64p)))
        return out


class ObsBuilder(_Handle):
    """Builds o_t = [s_t, g_t] for one goal set exactly as the C++ ObservationBuilder
    (hdc_obs_builder); one per robot and thread. It keeps the robot data alive."""

    _free = _lib.hdc_obs_builder_free

    def __init__(self, robot: Robot, goal: Union[str, int] = "3point", model: Optional["Model"] = None) -> None:
        """model: build what that model was trained with instead (its goal set and optional
        observation terms: latency, prev_action; hdc_obs_builder_create_for_model)."""
        super().__init__()
        if model is None:
            _check(_lib.hdc_obs_builder_create(robot._handle, _body_set(goal), ctypes.byref(self._h)))
        else:
            _check(_lib.hdc_obs_builder_create_for_model(robot._handle, model._handle, ctypes.byref(self._h)))
        self.dim = int(_lib.hdc_obs_builder_dim(self._h))
        self.num_joints = robot.num_joints
        self.num_bodies = int(_lib.hdc_obs_builder_num_bodies(self._h))
        terms = int(_lib.hdc_obs_builder_terms(self._h))
        self.has_latency = bool(terms & OBS_TERM_LATENCY)        # set_latency applies
        self.has_prev_action = bool(terms & OBS_TERM_PREV_ACTION)  # set_prev_action applies

    def set_latency(self, seconds: float) -> None:
        """The value of the latency term (the robot's measured control latency, s)."""
        _check(_lib.hdc_obs_builder_set_latency(self._handle, float(seconds)))

    def set_prev_action(self, targets) -> None:
        """The value of the previous-action term: q at reset, then each step's output."""
        a = _array(targets, np.float32, self.num_joints, "targets")
        _check(_lib.hdc_obs_builder_set_prev_action(self._handle, _ptr(a, _f32p)))

    def build(self, root_pos, root_quat_wxyz, q, qd, imu_gyro, imu_quat_wxyz, ref_pos, ref_vel,
              out: Optional[np.ndarray] = None) -> np.ndarray:
        """The observation (dim float32) of a measured state and the goal set's reference body
        positions / velocities ([J, 3], world frame, at the time the action will act)."""
        nj, nb = self.num_joints, self.num_bodies
        arrays = [_array(root_pos, np.float64, 3, "root_pos"), _array(root_quat_wxyz, np.float64, 4, "root_quat_wxyz"),
                  _array(q, np.float64, nj, "q"), _array(qd, np.float64, nj, "qd"),
                  _array(imu_gyro, np.float64, 3, "imu_gyro"), _array(imu_quat_wxyz, np.float64, 4, "imu_quat_wxyz")]
        state = _RobotState(*[_ptr(a, _f64p) for a in arrays])
        rp = _array(ref_pos, np.float64, 3 * nb, "ref_pos")
        rv = _array(ref_vel, np.float64, 3 * nb, "ref_vel")
        if out is None:
            out = np.empty(self.dim, np.float32)
        elif out.dtype != np.float32 or not out.flags.c_contiguous or out.size != self.dim:
            raise ShapeError(E_SHAPE, f"out must be a contiguous float32 array of {self.dim} values")
        _check(_lib.hdc_obs_builder_build(self._handle, ctypes.byref(state), _ptr(rp, _f64p), _ptr(rv, _f64p),
                                          _ptr(out, _f32p)))
        return out


__all__ = ["Error", "InvalidArgumentError", "IoError", "FormatError", "ShapeError", "NonFiniteError", "StateError",
           "InternalError", "version", "status_str", "last_error", "log_set", "alpha_bar", "posterior", "Model",
           "ModelInfo", "Controller", "Robot", "ObsBuilder", "BODIES_3POINT", "BODIES_FULL", "BETA_LINEAR",
           "BETA_SQUAREDCOS_CAP_V2"]
