/* clapack_stubs.c: the three ATLAS-only symbols Debian's libghmm.so.1 needs in order to load.
 *
 * Debian builds GHMM against ATLAS's clapack interface, but no Debian package provides
 * clapack_dgetrf, clapack_dgetri or clapack_dpotrf, so the dynamic loader refuses libghmm.so.1
 * unless the program defines them. Only GHMM's continuous (multivariate normal) code calls them;
 * the discrete code this benchmark runs never does, so each stub aborts loudly if it is reached. */
#include <stdio.h>
#include <stdlib.h>

static void unreachable(const char* name) {
  fprintf(stderr, "compare-ghmm: GHMM called %s, which this driver only stubs\n", name);
  abort();
}

int clapack_dgetrf(void) { unreachable("clapack_dgetrf"); return 0; }
int clapack_dgetri(void) { unreachable("clapack_dgetri"); return 0; }
int clapack_dpotrf(void) { unreachable("clapack_dpotrf"); return 0; }
