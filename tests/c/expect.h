/* A minimal check macro shared by the C99 API tests: counts failures, keeps going. */
#ifndef HDC_TEST_EXPECT_H
#define HDC_TEST_EXPECT_H

#include <stdio.h>

static int failures = 0;
#define EXPECT(cond)                                                              \
  do {                                                                            \
    if (!(cond)) {                                                                \
      fprintf(stderr, "%s:%d: EXPECT(%s) failed\n", __FILE__, __LINE__, #cond); \
      ++failures;                                                                 \
    }                                                                             \
  } while (0)

#endif
