/* Host test driver: reads binary records {int32 fn, a, b, g, prior0, prior1} from stdin and writes
 * {int32 status, len0, len1} to stdout, calling the generated API. prior* preset len[] so a test can check
 * that an out-of-range call leaves it untouched. */
#include <stdint.h>
#include <stdio.h>

#include "parr_kinematics.h"

int main(void)
{
    int32_t rec[6];
    while (fread(rec, sizeof rec[0], 6, stdin) == 6) {
        int32_t len[2] = {rec[4], rec[5]};
        parr_status_t st;
        switch (rec[0]) {
        case 0: st = parr_ik(rec[1], rec[2], rec[3], len); break;
        case 1: st = parr_ik_dopl(rec[1], len); break;
        case 2: st = parr_ik_inev(rec[1], len); break;
        default: return 2;
        }
        int32_t out[3] = {(int32_t)st, len[0], len[1]};
        if (fwrite(out, sizeof out[0], 3, stdout) != 3) {
            return 3;
        }
    }
    return 0;
}
