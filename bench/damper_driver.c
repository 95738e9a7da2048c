/* Damper cost driver: the force of one damper model under a prescribed
 * stroke, in C, timed (make bench; bench/damper.py drives it).
 *
 *   damper_driver algebraic <h> <n_steps> <volts> <reps> <out.f64>
 *   damper_driver boucwen   <h> <n_steps> <volts> <reps> <out.f64>  < params
 *
 * The stroke samples come from stdin (binary doubles, written by
 * bench/damper.py, so this file holds no test numbers):
 *   algebraic: n_steps pairs (xd, sgn_xdd), one per sample; the firmware's
 *              mrs_damper_force_f32 is evaluated once per sample (default
 *              parameters, as bindings.firmware.Damper() has them);
 *   boucwen:   the 14 fs_boucwen_params values in field order, then x and xd
 *              on the half-step grid (2*n_steps + 1 pairs); the fast path's
 *              fs_damper_force (sim/csrc) integrated by classical RK4 at
 *              step h, as sim.boucwen.rk4_response does.
 * The stroke is read before timing, so the timed loop is the model and its
 * integrator only. Prints the best wall time of `reps` runs in ns; writes
 * the forces of the last run (n_steps doubles, at each step's start) to
 * out.f64 for the accuracy check. */
/* clock_gettime under -std=c11 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fs_damper.h"
#include "mrsusp.h"

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static int read_doubles(double *dst, size_t n)
{
    return fread(dst, sizeof *dst, n, stdin) == n ? 0 : -1;
}

static void run_algebraic(const mrs_damper_f32 *D, const double *in, uint32_t n, float v,
                          double *out)
{
    for (uint32_t i = 0; i < n; ++i) {
        out[i] = (double)mrs_damper_force_f32(D, (float)in[2u * i], (float)in[2u * i + 1u], v);
    }
}

/* RK4 of the three Bouc-Wen states; s[2k] is the stroke at t = k*h/2. */
static void run_boucwen(const fs_damper *D, const double *s, uint32_t n, double h, double v,
                        double *out)
{
    double zs[3] = {0.0, 0.0, v}, d1[3], d2[3], d3[3], d4[3], tmp[3];
    for (uint32_t k = 0; k < n; ++k) {
        const double *a = &s[4u * k], *m = &s[4u * k + 2u], *b = &s[4u * k + 4u];
        out[k] = fs_damper_force(D, a[0], a[1], 0.0, v, zs, d1);
        for (int j = 0; j < 3; ++j) tmp[j] = zs[j] + 0.5 * h * d1[j];
        (void)fs_damper_force(D, m[0], m[1], 0.0, v, tmp, d2);
        for (int j = 0; j < 3; ++j) tmp[j] = zs[j] + 0.5 * h * d2[j];
        (void)fs_damper_force(D, m[0], m[1], 0.0, v, tmp, d3);
        for (int j = 0; j < 3; ++j) tmp[j] = zs[j] + h * d3[j];
        (void)fs_damper_force(D, b[0], b[1], 0.0, v, tmp, d4);
        for (int j = 0; j < 3; ++j) zs[j] += (h / 6.0) * (d1[j] + 2.0 * (d2[j] + d3[j]) + d4[j]);
    }
}

int main(int argc, char **argv)
{
    if (argc != 7 || (strcmp(argv[1], "algebraic") != 0 && strcmp(argv[1], "boucwen") != 0)) {
        fprintf(stderr, "usage: %s <algebraic|boucwen> <h> <n_steps> <volts> <reps> <out.f64>\n",
                argv[0]);
        return 2;
    }
    const int bw = strcmp(argv[1], "boucwen") == 0;
    const double h = strtod(argv[2], NULL), v = strtod(argv[4], NULL);
    const long n = strtol(argv[3], NULL, 10), reps = strtol(argv[5], NULL, 10);
    if (!(h > 0.0) || n < 1 || n > 100000000L || reps < 1) {
        fprintf(stderr, "bad h, n_steps or reps\n");
        return 2;
    }
    const size_t n_in = bw ? 2u * (2u * (size_t)n + 1u) : 2u * (size_t)n;
    double *in = malloc(n_in * sizeof *in), *out = malloc((size_t)n * sizeof *out);
    if (in == NULL || out == NULL) {
        fprintf(stderr, "out of memory\n");
        return 1;
    }
    fs_damper D;
    mrs_damper_f32 M;
    mrs_status_t st;
    if (bw) {
        fs_damper_params p;
        memset(&p, 0, sizeof p);
        p.kind = FS_DAMPER_BOUCWEN;
        /* fs_boucwen_params is 14 doubles in field order, no padding. */
        if (read_doubles(&p.bw.c0a, sizeof p.bw / sizeof(double)) != 0) {
            fprintf(stderr, "stdin: expected the Bouc-Wen parameters\n");
            return 2;
        }
        st = fs_damper_init(&D, &p);
    } else {
        mrs_damper_params_f32 p;
        mrs_damper_params_default_f32(&p);
        st = mrs_damper_init_f32(&M, &p);
    }
    if (st != MRS_OK) {
        fprintf(stderr, "damper init: %s\n", mrs_status_message(st));
        return 1;
    }
    if (read_doubles(in, n_in) != 0) {
        fprintf(stderr, "stdin: expected %zu stroke values\n", n_in);
        return 2;
    }
    double best = -1.0;
    for (long r = 0; r < reps; ++r) {
        const double t0 = now_ns();
        if (bw) {
            run_boucwen(&D, in, (uint32_t)n, h, v, out);
        } else {
            run_algebraic(&M, in, (uint32_t)n, (float)v, out);
        }
        const double dt = now_ns() - t0;
        if (best < 0.0 || dt < best) {
            best = dt;
        }
    }
    FILE *f = fopen(argv[6], "wb");
    if (f == NULL || fwrite(out, sizeof *out, (size_t)n, f) != (size_t)n || fclose(f) != 0) {
        fprintf(stderr, "%s: %s\n", argv[6], strerror(errno));
        return 1;
    }
    printf("best_ns %.0f\n", best);
    free(in);
    free(out);
    return 0;
}
