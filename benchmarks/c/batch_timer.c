/* Times the generated batch functions in C (no Python in the timed loop).
 *
 * Built by benchmarks/bench_kinematics.py against one generated robot:
 *   gcc -std=c99 -O3 -fno-math-errno -DRSS6_HEADER='"rss6opt_paper_<hash>.h"' -DRSS6_PREFIX=paper_ \
 *       batch_timer.c rss6opt_paper_<hash>.c unrolled_dk.c -lm
 *
 * usage: batch_timer MODE N REPEATS INFILE OUTFILE
 *   MODE ik_j1_j2      in: pose[6N], branch[6N]   out: theta[6N], c[6N], j1[6N], J2[36N]
 *   MODE ik_jacobians  in: pose[6N], branch[6N]   out: theta, c, j1, j1_scaled [6N each], det[N]
 *   MODE dk_newton     in: theta[6N], guess[6N]   out: pose[6N], iterations[N], residual[N],
 *                                                      success[N]
 *   MODE dk_unrolled   as dk_newton, with CasADi's code of the unrolled SX iteration
 * Files are raw little-endian doubles. Prints one JSON line: the best and median seconds of one
 * batch over REPEATS runs. The outputs of the last run are written so that the caller can check
 * them against the SX Functions (and so that the compiler cannot drop the work).
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include RSS6_HEADER

#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)
#define FN(name) CAT(RSS6_PREFIX, name)

/* CasADi's code of the unrolled, masked SX Newton iteration (for comparison only). */
int unrolled_dk_newton(const casadi_real** arg, casadi_real** res, casadi_int* iw,
                       casadi_real* w, int mem);

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double) t.tv_sec + 1e-9 * (double) t.tv_nsec;
}

static int cmp(const void* a, const void* b) {
  double x = *(const double*) a, y = *(const double*) b;
  return (x > y) - (x < y);
}

static int dk_unrolled_batch(long n, const double* theta, const double* guess, double* pose,
                             double* iters, double* resid, double* ok) {
  const casadi_real* arg[2];
  casadi_real* res[4];
  casadi_real w[512];
  long k;
  for (k = 0; k < n; ++k) {
    arg[0] = theta + 6 * k; arg[1] = guess + 6 * k;
    res[0] = pose + 6 * k; res[1] = iters + k; res[2] = resid + k; res[3] = ok + k;
    if (unrolled_dk_newton(arg, res, 0, w, 0)) return 1;
  }
  return 0;
}

int main(int argc, char** argv) {
  long n;
  int repeats, r, n_in, n_out;
  double *in, *out, *times, t0;
  FILE* f;
  const char* mode;
  if (argc != 6) {
    fprintf(stderr, "usage: %s MODE N REPEATS INFILE OUTFILE\n", argv[0]);
    return 2;
  }
  mode = argv[1];
  n = atol(argv[2]);
  repeats = atoi(argv[3]);
  if (n <= 0 || repeats <= 0) return 2;
  if (!strcmp(mode, "ik_j1_j2")) { n_in = 12; n_out = 54; }
  else if (!strcmp(mode, "ik_jacobians")) { n_in = 12; n_out = 25; }
  else if (!strcmp(mode, "dk_newton") || !strcmp(mode, "dk_unrolled")) { n_in = 12; n_out = 9; }
  else { fprintf(stderr, "unknown mode %s\n", mode); return 2; }
  in = malloc(sizeof(double) * (size_t) (n_in * n));
  out = malloc(sizeof(double) * (size_t) (n_out * n));
  times = malloc(sizeof(double) * (size_t) repeats);
  if (!in || !out || !times) return 3;
  f = fopen(argv[4], "rb");
  if (!f || fread(in, sizeof(double), (size_t) (n_in * n), f) != (size_t) (n_in * n)) return 4;
  fclose(f);
  for (r = 0; r < repeats; ++r) {
    double* a = in;
    double* b = in + 6 * n;
    double* o = out;
    int status = 0;
    t0 = now();
    if (!strcmp(mode, "ik_j1_j2")) {
      status = FN(ik_j1_j2_batch)(n, a, b, o, o + 6 * n, o + 12 * n, o + 18 * n);
    } else if (!strcmp(mode, "ik_jacobians")) {
      status = FN(ik_jacobians_batch)(n, a, b, o, o + 6 * n, o + 12 * n, o + 18 * n, o + 24 * n);
    } else if (!strcmp(mode, "dk_newton")) {
      status = FN(dk_newton_batch)(n, a, b, o, o + 6 * n, o + 7 * n, o + 8 * n);
    } else {
      status = dk_unrolled_batch(n, a, b, o, o + 6 * n, o + 7 * n, o + 8 * n);
    }
    times[r] = now() - t0;
    if (status) return 5;
  }
  f = fopen(argv[5], "wb");
  if (!f || fwrite(out, sizeof(double), (size_t) (n_out * n), f) != (size_t) (n_out * n)) return 6;
  fclose(f);
  qsort(times, (size_t) repeats, sizeof(double), cmp);
  printf("{\"mode\": \"%s\", \"n\": %ld, \"repeats\": %d, \"best_s\": %.9g, "
         "\"median_s\": %.9g}\n", mode, n, repeats, times[0], times[repeats / 2]);
  free(in); free(out); free(times);
  return 0;
}
