/* A STREAM-like memory bandwidth measurement (McCalpin's STREAM kernels, not the official
 * benchmark): copy a[i] = b[i] (16 bytes moved per element) and triad a[i] = b[i] + s*c[i]
 * (24 bytes), over arrays far larger than the caches, with OMP_NUM_THREADS threads; the best of
 * REPS repetitions, in GB/s (1e9 bytes/s, write-allocate traffic not counted, as STREAM does).
 * It is the limit a streaming kernel meets on this machine: `make bench` prints it beside
 * softstep's bytes per second at lattice-40.
 * Build: cc -O3 -march=native -fopenmp -o stream stream.c   Run: OMP_NUM_THREADS=2 stream [MB] [REPS]
 */
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv) {
  size_t mb = argc > 1 ? (size_t)atol(argv[1]) : 128, reps = argc > 2 ? (size_t)atol(argv[2]) : 10;
  size_t n = mb * 1000 * 1000 / 8;
  double *a = malloc(n * sizeof(double)), *b = malloc(n * sizeof(double)), *c = malloc(n * sizeof(double));
  if (!a || !b || !c) { fprintf(stderr, "stream: cannot allocate 3 x %zu MB\n", mb); return 2; }
  #pragma omp parallel for schedule(static)
  for (size_t i = 0; i < n; i++) { a[i] = 0.0; b[i] = 1.0; c[i] = 2.0; } /* first touch by the owner */
  double copy = 1e30, triad = 1e30, s = 3.0;
  for (size_t r = 0; r < reps; r++) {
    double t0 = omp_get_wtime();
    #pragma omp parallel for schedule(static)
    for (size_t i = 0; i < n; i++) a[i] = b[i];
    double t1 = omp_get_wtime();
    #pragma omp parallel for schedule(static)
    for (size_t i = 0; i < n; i++) a[i] = b[i] + s * c[i];
    double t2 = omp_get_wtime();
    if (t1 - t0 < copy) copy = t1 - t0;
    if (t2 - t1 < triad) triad = t2 - t1;
  }
  double check = 0; for (size_t i = 0; i < n; i += 4096) check += a[i];
  printf("threads %d array_mb %zu copy_gb_per_s %.3f triad_gb_per_s %.3f check %.1f\n", omp_get_max_threads(), mb,
         16.0 * n / copy / 1e9, 24.0 * n / triad / 1e9, check);
  return 0;
}
