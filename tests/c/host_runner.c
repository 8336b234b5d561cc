/* Host test driver: reads binary records {int32 fn, angle[PARR_API_MAX_ANGLES], prior0, prior1} from stdin and
 * writes {int32 status, len0, len1} to stdout, calling API function number fn through the generated dispatch
 * (parr_api_dispatch.h, from parr_codegen/api.py). prior* preset len[] so a test can check that an
 * out-of-range call leaves it untouched. */
#include <stdint.h>
#include <stdio.h>

#include "parr_api_dispatch.h"

#define REC_WORDS (1 + PARR_API_MAX_ANGLES + 2)

int main(void)
{
    int32_t rec[REC_WORDS];
    parr_api_init();
    while (fread(rec, sizeof rec[0], REC_WORDS, stdin) == REC_WORDS) {
        int32_t len[2] = {rec[1 + PARR_API_MAX_ANGLES], rec[2 + PARR_API_MAX_ANGLES]};
        const int32_t st = parr_api_call(rec[0], &rec[1], len);
        if (st < 0) {
            return 2;
        }
        int32_t out[3] = {st, len[0], len[1]};
        if (fwrite(out, sizeof out[0], 3, stdout) != 3) {
            return 3;
        }
    }
    return 0;
}
