/*
 * Golden-vector runner: calls the generated API on every case of golden_vectors.h and prints one line per
 * case, "<status> <len0> <len1> <servo>" in hex (len and servo start as 0x5A5A5A5A so "left untouched" is visible; only
 * parr_ik_track writes servo), then "END".
 * The same file builds for the host (-DPARR_HOST, stdout) and for a Cortex-M3 under QEMU (semihosting), so the
 * two outputs can be compared byte for byte. No printf: the target image stays free of newlib's stdio.
 */
#include <stdint.h>

#include "parr_api_dispatch.h" /* parr_api_call(): the API functions by number, generated from the API */
#include "golden_vectors.h"    /* PARR_GOLDEN_N, parr_golden[][1 + PARR_API_MAX_ANGLES] = {function, angles} */

/* parr_ik_track and parr_track_init on one state, in the order of the cases (numbers PARR_GOLDEN_TRACK, +1) */
#define PARR_GOLDEN_TRACK 100
static parr_track_t track;

static int32_t call(const int32_t *c, int32_t len[2], int32_t *servo)
{
    if (c[0] == PARR_GOLDEN_TRACK) {
        return (int32_t)parr_ik_track(&track, c[1], c[2], c[3], len, servo);
    }
    if (c[0] == PARR_GOLDEN_TRACK + 1) {
        parr_track_init(&track);
        return 0;
    }
    return parr_api_call(c[0], &c[1], len);
}

#ifdef PARR_HOST
#include <stdio.h>
static void emit(const char *text)
{
    (void)fputs(text, stdout);
}
static void finish(void)
{
    (void)fflush(stdout);
}
#else
/* ARM semihosting (BKPT 0xAB): r0 = operation, r1 = parameter. */
static uint32_t semihost(uint32_t op, const void *arg)
{
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}
#define SYS_WRITE0 0x04u
#define SYS_EXIT 0x18u
#define ADP_STOPPED_APPLICATION_EXIT 0x20026u
static void emit(const char *text)
{
    (void)semihost(SYS_WRITE0, text);
}
static void finish(void)
{
    (void)semihost(SYS_EXIT, (const void *)ADP_STOPPED_APPLICATION_EXIT); /* v7-M: reason passed by value */
}
#endif

static char *put_hex(char *p, uint32_t v)
{
    int shift;
    for (shift = 28; shift >= 0; shift -= 4) {
        *p++ = "0123456789abcdef"[(v >> shift) & 0xFu];
    }
    return p;
}

#define LINES_PER_WRITE 16 /* fewer semihosting traps, fast enough under QEMU */

int main(void)
{
    static char buf[LINES_PER_WRITE * 36 + 1];
    char *p = buf;
    uint32_t i;
    parr_api_init();
    for (i = 0u; i < (uint32_t)PARR_GOLDEN_N; ++i) {
        const int32_t *c = parr_golden[i];
        int32_t len[2] = {0x5A5A5A5A, 0x5A5A5A5A};
        int32_t servo = 0x5A5A5A5A;
        const int32_t st = call(c, len, &servo);
        p = put_hex(p, (uint32_t)st);
        *p++ = ' ';
        p = put_hex(p, (uint32_t)len[0]);
        *p++ = ' ';
        p = put_hex(p, (uint32_t)len[1]);
        *p++ = ' ';
        p = put_hex(p, (uint32_t)servo);
        *p++ = '\n';
        if ((i + 1u) % LINES_PER_WRITE == 0u) {
            *p = '\0';
            emit(buf);
            p = buf;
        }
    }
    *p = '\0';
    emit(buf);
    emit("END\n");
    finish();
    return 0;
}
