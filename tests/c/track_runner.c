/* Host test driver for parr_ik_track: reads binary records {int32 op, alpha, beta, gamma, prior0, prior1,
 * prior_servo} from stdin; op 0 calls parr_track_init (and writes a dummy record), op 1 calls parr_ik_track on the
 * one state the driver owns. Writes {int32 status, len0, len1, servo} and then the whole state, so a test can
 * follow it call by call. */
#include <stdint.h>
#include <stdio.h>

#include "parr_kinematics.h"

int main(void)
{
    static parr_track_t t;
    int32_t rec[7];
    parr_track_init(&t);
    while (fread(rec, sizeof rec[0], 7, stdin) == 7) {
        int32_t len[2] = {rec[4], rec[5]};
        int32_t servo = rec[6];
        int32_t st = -1;
        if (rec[0] == 0) {
            parr_track_init(&t);
        } else {
            st = (int32_t)parr_ik_track(&t, rec[1], rec[2], rec[3], len, &servo);
        }
        int32_t out[4] = {st, len[0], len[1], servo};
        if (fwrite(out, sizeof out[0], 4, stdout) != 4 || fwrite(&t, sizeof t, 1, stdout) != 1) {
            return 3;
        }
    }
    return 0;
}
