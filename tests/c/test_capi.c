/* The C API compiled as C99: scheduler values against the formulas, statuses, messages. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hdc.h"

#include "expect.h"

static int log_calls = 0;
static char log_last[HDC_ERROR_MAX];
static void on_log(hdc_log_level level, const char* message, void* user) {
  if (level == HDC_LOG_ERROR && user == (void*)&log_calls) {
    ++log_calls;
    strncpy(log_last, message, sizeof log_last - 1);
  }
}

static int rel_close(double got, double want) {
  return fabs(got - want) <= 1e-12 * fabs(want) || (want == 0.0 && fabs(got) <= 1e-15);
}

/* ᾱ from the formulas, in the simplest way (running product). */
static double alpha_bar_formula(const hdc_schedule_params* p, int k) {
  double ab = 1.0;
  int i;
  for (i = 1; i <= k; ++i) {
    double b;
    if (p->beta_schedule == HDC_BETA_LINEAR) {
      b = p->num_levels == 1 ? p->beta_start
                             : p->beta_start + (i - 1) * (p->beta_end - p->beta_start) / (p->num_levels - 1);
    } else {
      const double pi = 3.14159265358979323846;
      double t1 = (double)i / p->num_levels, t0 = (double)(i - 1) / p->num_levels;
      double a1 = cos((t1 + 0.008) / 1.008 * pi / 2), a0 = cos((t0 + 0.008) / 1.008 * pi / 2);
      b = 1.0 - (a1 * a1) / (a0 * a0);
      if (b > 0.999) b = 0.999;
    }
    ab *= 1.0 - b;
  }
  return ab;
}

int main(void) {
  hdc_schedule_params p;
  double v, c0, ct, sg;
  int sched, k, s;
  const int ns[3] = {4, 16, 64};
  int ni;

  /* The linked library, this header's macros and CMake's project version agree. */
  {
    char from_macros[32];
    sprintf(from_macros, "%d.%d.%d", HDC_VERSION_MAJOR, HDC_VERSION_MINOR, HDC_VERSION_PATCH);
    EXPECT(strcmp(hdc_version(), from_macros) == 0);
    EXPECT(strcmp(hdc_version(), HDC_PROJECT_VERSION) == 0);
  }
  EXPECT(strcmp(hdc_status_str(HDC_OK), "ok") == 0);
  EXPECT(strcmp(hdc_status_str(HDC_E_NONFINITE), "non-finite value") == 0);
  EXPECT(strcmp(hdc_status_str((hdc_status)99), "unknown status") == 0);

  /* hdc_data_path: the shipped robot is found (the source tree's, unless $HDC_DATA_DIR has one),
   * a short buffer and NULLs are refused, a missing file is an I/O error naming the places. */
  {
    char path[4096], tiny[8];
    const char* rel = "robots/h1/h1.json";
    EXPECT(hdc_data_path(rel, path, sizeof path) == HDC_OK);
    EXPECT(strlen(path) > strlen(rel) && strcmp(path + strlen(path) - strlen(rel), rel) == 0);
    EXPECT(hdc_data_path(rel, tiny, sizeof tiny) == HDC_E_INVALID_ARGUMENT);
    EXPECT(strstr(hdc_last_error(), "out_size = 8 is too small") != NULL);
    EXPECT(hdc_data_path(NULL, path, sizeof path) == HDC_E_INVALID_ARGUMENT);
    EXPECT(hdc_data_path(rel, NULL, 0) == HDC_E_INVALID_ARGUMENT);
    EXPECT(hdc_data_path("weights/no-such-model.safetensors", path, sizeof path) == HDC_E_IO);
    EXPECT(strstr(hdc_last_error(), "hdc_data_path: weights/no-such-model.safetensors: not found") != NULL);
    EXPECT(strstr(hdc_last_error(), HDC_SOURCE_DIR " (source tree)") != NULL);
  }

  for (sched = 0; sched < 2; ++sched) {
    for (ni = 0; ni < 3; ++ni) {
      p.num_levels = ns[ni];
      p.beta_schedule = (hdc_beta_schedule)sched;
      p.beta_start = 1e-4;
      p.beta_end = 0.02;
      for (k = 0; k <= p.num_levels; ++k) {
        EXPECT(hdc_schedule_alpha_bar(&p, k, &v) == HDC_OK);
        EXPECT(rel_close(v, alpha_bar_formula(&p, k)));
      }
      for (k = 1; k <= p.num_levels; ++k) {
        for (s = 0; s < k; ++s) {
          double ak = alpha_bar_formula(&p, k), as = alpha_bar_formula(&p, s);
          /* running products lose a few ulps over long products: compare at 1e-10 here; the
             1e-12 check against exact values is tests/unit/test_schedule.cpp */
          double w0 = sqrt(as) * (1 - ak / as) / (1 - ak);
          double wt = sqrt(ak / as) * (1 - as) / (1 - ak);
          double ws = sqrt((1 - as) / (1 - ak) * (1 - ak / as));
          EXPECT(hdc_schedule_posterior(&p, k, s, &c0, &ct, &sg) == HDC_OK);
          EXPECT(fabs(c0 - w0) <= 1e-10 * fabs(w0) + 1e-15);
          EXPECT(fabs(ct - wt) <= 1e-10 * fabs(wt) + 1e-15);
          EXPECT(fabs(sg - ws) <= 1e-10 * fabs(ws) + 1e-15);
          if (s == 0) EXPECT(c0 == 1.0 && ct == 0.0 && sg == 0.0);
        }
      }
    }
  }

  /* Exact reference values (tests/data/schedule_reference.txt), 1e-12 relative. */
  {
    FILE* f = fopen(HDC_TEST_DATA_DIR "/schedule_reference.txt", "r");
    char kind[32], name[32];
    int n, a, b, checked = 0;
    double bs, be, x, y, z;
    EXPECT(f != NULL);
    while (f && fscanf(f, "%31s %31s %d %lf %lf", kind, name, &n, &bs, &be) == 5) {
      p.num_levels = n;
      p.beta_schedule = strcmp(name, "linear") == 0 ? HDC_BETA_LINEAR : HDC_BETA_SQUAREDCOS_CAP_V2;
      p.beta_start = bs;
      p.beta_end = be;
      if (strcmp(kind, "alpha_bar") == 0 && fscanf(f, "%d %lf", &a, &x) == 2) {
        EXPECT(hdc_schedule_alpha_bar(&p, a, &v) == HDC_OK);
        EXPECT(rel_close(v, x));
        ++checked;
      } else if (strcmp(kind, "posterior") == 0 && fscanf(f, "%d %d %lf %lf %lf", &a, &b, &x, &y, &z) == 5) {
        EXPECT(hdc_schedule_posterior(&p, a, b, &c0, &ct, &sg) == HDC_OK);
        EXPECT(rel_close(c0, x) && rel_close(ct, y) && rel_close(sg, z));
        ++checked;
      } else {
        int ch;
        while ((ch = fgetc(f)) != '\n' && ch != EOF) {
        }
      }
    }
    if (f) fclose(f);
    EXPECT(checked > 100);
  }

  /* Errors: status + message naming the problem. */
  p.num_levels = 16;
  p.beta_schedule = HDC_BETA_LINEAR;
  p.beta_start = 1e-4;
  p.beta_end = 0.02;
  EXPECT(hdc_schedule_alpha_bar(NULL, 0, &v) == HDC_E_INVALID_ARGUMENT);
  EXPECT(strstr(hdc_last_error(), "params is NULL") != NULL);
  EXPECT(hdc_schedule_alpha_bar(&p, 17, &v) == HDC_E_INVALID_ARGUMENT);
  EXPECT(strstr(hdc_last_error(), "level 17") != NULL);
  EXPECT(hdc_schedule_alpha_bar(&p, 0, NULL) == HDC_E_INVALID_ARGUMENT);
  EXPECT(hdc_schedule_posterior(&p, 4, 4, &c0, &ct, &sg) == HDC_E_INVALID_ARGUMENT);
  EXPECT(strstr(hdc_last_error(), "from 4 to 4") != NULL);
  p.beta_start = 0.5;
  p.beta_end = 0.1;
  EXPECT(hdc_schedule_alpha_bar(&p, 1, &v) == HDC_E_INVALID_ARGUMENT);
  EXPECT(strstr(hdc_last_error(), "beta_start") != NULL);
  p.num_levels = 0;
  EXPECT(hdc_schedule_posterior(&p, 1, 0, &c0, &ct, &sg) == HDC_E_INVALID_ARGUMENT);
  EXPECT(strstr(hdc_last_error(), "num_levels") != NULL);
  p.num_levels = 16;
  p.beta_schedule = (hdc_beta_schedule)7;
  EXPECT(hdc_schedule_alpha_bar(&p, 1, &v) == HDC_E_INVALID_ARGUMENT);
  EXPECT(strstr(hdc_last_error(), "beta_schedule") != NULL);

  /* Log callback: receives failures; removed with NULL. */
  hdc_log_set(on_log, &log_calls);
  EXPECT(hdc_schedule_alpha_bar(NULL, 0, &v) == HDC_E_INVALID_ARGUMENT);
  EXPECT(log_calls == 1 && strstr(log_last, "params is NULL") != NULL);
  hdc_log_set(NULL, NULL);
  EXPECT(hdc_schedule_alpha_bar(NULL, 0, &v) == HDC_E_INVALID_ARGUMENT);
  EXPECT(log_calls == 1);

  /* Over-long messages are truncated, never overflow. */
  {
    char longpath[2000];
    memset(longpath, 'x', sizeof longpath - 1);
    longpath[sizeof longpath - 1] = '\0';
    {
      hdc_robot* r = NULL;
      EXPECT(hdc_robot_load(longpath, &r) != HDC_OK && r == NULL);
      EXPECT(strlen(hdc_last_error()) == HDC_ERROR_MAX - 1);
    }
  }

  if (failures) fprintf(stderr, "%d failure(s)\n", failures);
  else printf("C API test passed\n");
  return failures ? 1 : 0;
}
