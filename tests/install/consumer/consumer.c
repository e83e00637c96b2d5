/* Out-of-tree C99 consumer of the installed C API (<hdc.h>, libhdc.so). Exit 0 = all good. */
#include <hdc.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

static int fail(const char* what) {
  fprintf(stderr, "consumer_c: %s (%s)\n", what, hdc_last_error());
  return 1;
}

int main(void) {
  char expect[32];
  hdc_schedule_params sp;
  double abar = 0.0, pos[3 * 23];
  const double root[3] = {0.0, 0.0, 0.98}, quat[4] = {1.0, 0.0, 0.0, 0.0};
  double q[19] = {0};
  hdc_robot* robot = NULL;
  int ok;

  snprintf(expect, sizeof expect, "%d.%d.%d", HDC_VERSION_MAJOR, HDC_VERSION_MINOR, HDC_VERSION_PATCH);
  if (strcmp(hdc_version(), expect) != 0) return fail("hdc_version() differs from the header's version macros");

  sp.num_levels = 16;
  sp.beta_schedule = HDC_BETA_SQUAREDCOS_CAP_V2;
  sp.beta_start = 1e-4;
  sp.beta_end = 0.02;
  if (hdc_schedule_alpha_bar(&sp, 0, &abar) != HDC_OK || abar != 1.0) return fail("alpha_bar(0) != 1");
  if (hdc_schedule_alpha_bar(&sp, 99, &abar) != HDC_E_INVALID_ARGUMENT) return fail("level 99 accepted");

  if (hdc_robot_load(HDC_ROBOTS_DIR "/h1/h1.json", &robot) != HDC_OK) return fail("hdc_robot_load");
  ok = hdc_robot_num_joints(robot) == 19 && hdc_robot_num_bodies(robot, HDC_BODIES_FULL) == 23;
  /* Zero pose: the head (last full-set body) is 0.75 m above the pelvis. */
  ok = ok && hdc_robot_body_positions(robot, HDC_BODIES_FULL, root, quat, q, pos) == HDC_OK;
  ok = ok && fabs(pos[3 * 22 + 2] - (0.98 + 0.75)) < 1e-9;
  hdc_robot_free(robot);
  if (!ok) return fail("H1 robot from the installed share/hdc/robots has the wrong shape");
  printf("consumer_c: libhdc %s, H1 19 joints / 23 bodies, head z %.3f\n", hdc_version(), pos[3 * 22 + 2]);
  return 0;
}
