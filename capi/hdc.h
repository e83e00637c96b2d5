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
/* Message of this thread's last failed call ("" if none). */
HDC_API const char* hdc_last_error(void);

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

#ifdef __cplusplus
}
#endif

#endif /* HDC_H */
