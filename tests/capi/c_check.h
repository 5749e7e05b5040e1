/* What the C API's C11 test programs share: CHECK counts a failed condition
 * and names its file and line; checks_passed() is main's exit status. */
#ifndef KNEECTL_TESTS_C_CHECK_H
#define KNEECTL_TESTS_C_CHECK_H

#include <stdio.h>

static int failures = 0;

#define CHECK(cond)                                                              \
  do {                                                                           \
    if (!(cond)) {                                                               \
      fprintf(stderr, "%s:%d: CHECK(%s) failed\n", __FILE__, __LINE__, #cond); \
      ++failures;                                                                \
    }                                                                            \
  } while (0)

/* 0 when every check held, else 1 after saying how many failed. */
static inline int checks_passed(const char* program) {
  if (failures != 0) {
    fprintf(stderr, "%d check(s) failed\n", failures);
    return 1;
  }
  printf("%s: all checks passed\n", program);
  return 0;
}

#endif
