/* Host test driver for parr_ik_rates: reads binary records {int32 alpha, beta, gamma, dalpha, dbeta, dgamma, prior}
 * from stdin and writes {int32 status, len[0], len[1], rate[0], rate[1]}; both outputs start as copies of prior,
 * so an untouched output shows. */
#include <stdint.h>
#include <stdio.h>

#include "parr_kinematics.h"

int main(void)
{
    int32_t rec[7];
    while (fread(rec, sizeof rec[0], 7, stdin) == 7) {
        int32_t len[2] = {rec[6], rec[6]};
        int32_t rate[2] = {rec[6], rec[6]};
        const int32_t st = (int32_t)parr_ik_rates(rec[0], rec[1], rec[2], rec[3], rec[4], rec[5], len, rate);
        const int32_t out[5] = {st, len[0], len[1], rate[0], rate[1]};
        if (fwrite(out, sizeof out[0], 5, stdout) != 5) {
            return 3;
        }
    }
    return 0;
}
