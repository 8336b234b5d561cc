/* Host test driver for parr_joint_torques: reads binary records {int32 alpha, beta, gamma, force[0], force[1],
 * servo_torque, prior} from stdin and writes {int32 status, torque[0..2]}; torque starts as three copies of prior, so
 * an untouched output shows. */
#include <stdint.h>
#include <stdio.h>

#include "parr_kinematics.h"

int main(void)
{
    int32_t rec[7];
    while (fread(rec, sizeof rec[0], 7, stdin) == 7) {
        const int32_t force[2] = {rec[3], rec[4]};
        int32_t torque[3] = {rec[6], rec[6], rec[6]};
        const int32_t st = (int32_t)parr_joint_torques(rec[0], rec[1], rec[2], force, rec[5], torque);
        const int32_t out[4] = {st, torque[0], torque[1], torque[2]};
        if (fwrite(out, sizeof out[0], 4, stdout) != 4) {
            return 3;
        }
    }
    return 0;
}
