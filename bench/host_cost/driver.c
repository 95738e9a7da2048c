/* Host cost driver: the ECU step over the golden input vectors, for
 * valgrind --tool=callgrind.
 *
 *   driver <clean|all> <passes>
 *
 * Steps the first MRS_GOLDEN_CLEAN_TICKS ticks (clean) or all ticks `passes`
 * times, each pass from the reset state, exactly as the target program's
 * timed loops do (outputs into an array, nothing else in the loop). Running
 * it with passes P and 2P and differencing the instruction totals cancels
 * start-up, libc and the loader. Prints a checksum of the last pass's
 * voltages, which also keeps the outputs observable. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mrsusp.h"
#include "vectors.h"

static float float_of(uint32_t b)
{
    float x;
    memcpy(&x, &b, sizeof x);
    return x;
}

int main(int argc, char **argv)
{
    static mrs_meas_f32 meas[MRS_GOLDEN_TICKS];
    static mrs_ecu_out_f32 out[MRS_GOLDEN_TICKS];
    mrs_ecu_params_f32 params;
    mrs_ecu_f32 ecu;
    char *end = NULL;

    const unsigned long passes = (argc == 3) ? strtoul(argv[2], &end, 10) : 0ul;
    if (argc != 3 || (strcmp(argv[1], "clean") != 0 && strcmp(argv[1], "all") != 0) ||
        end == argv[2] || *end != '\0' || passes == 0ul) {
        fprintf(stderr, "usage: %s <clean|all> <passes >= 1>\n", argv[0]);
        return 2;
    }
    const uint32_t n = (strcmp(argv[1], "clean") == 0) ? MRS_GOLDEN_CLEAN_TICKS : MRS_GOLDEN_TICKS;
    for (uint32_t i = 0; i < MRS_GOLDEN_TICKS; ++i) {
        meas[i].body_acc = float_of(mrs_golden_bits[i][0]);
        meas[i].wheel_acc = float_of(mrs_golden_bits[i][1]);
        meas[i].stroke = 0.0f;
        meas[i].stroke_valid = false;
    }
    mrs_ecu_params_default_f32(&params);
    const mrs_status_t st = mrs_ecu_init_f32(&ecu, &params);
    if (st != MRS_OK) {
        fprintf(stderr, "init: %s\n", mrs_status_message(st));
        return 1;
    }
    for (unsigned long r = 0; r < passes; ++r) {
        for (uint32_t i = 0; i < n; ++i) {
            mrs_ecu_step_f32(&ecu, &meas[i], &out[i]);
        }
        mrs_ecu_reset_f32(&ecu);
    }
    float sum = 0.0f;
    for (uint32_t i = 0; i < n; ++i) {
        sum += out[i].voltage;
    }
    printf("%lu passes of %u ticks, voltage sum %a\n", passes, (unsigned)n, (double)sum);
    return 0;
}
