/* Host test driver for parr_jacobian: reads binary records {int32 alpha, beta, gamma, prior} from stdin and
 * writes {int32 status, jac[0][0..2], jac[1][0..2]}; jac starts as six copies of prior, so an untouched output
 * shows. */
#include <stdint.h>
#include <stdio.h>

#include "parr_kinematics.h"

int main(void)
{
    int32_t rec[4];
    while (fread(rec, sizeof rec[0], 4, stdin) == 4) {
        int32_t jac[2][3] = {{rec[3], rec[3], rec[3]}, {rec[3], rec[3], rec[3]}};
        const int32_t st = (int32_t)parr_jacobian(rec[0], rec[1], rec[2], jac);
        const int32_t out[7] = {st, jac[0][0], jac[0][1], jac[0][2], jac[1][0], jac[1][1], jac[1][2]};
        if (fwrite(out, sizeof out[0], 7, stdout) != 7) {
            return 3;
        }
    }
    return 0;
}
