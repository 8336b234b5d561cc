/* Known instruction sequences for the counter's tests: each function's executed-instruction count and cycle
 * estimate follow from its text (see tests/target/test_cm3_counter.py). */
    .syntax unified
    .thumb

/* 12 instructions on every path: 2 IT blocks, one of whose conditional parts always fails. */
    .global it_block
    .thumb_func
it_block:
    movs r1, #0
    cmp r0, #0
    ite ne
    movne r1, #1
    moveq r1, #2
    itttt ne
    addne r1, r1, #1
    addne r1, r1, #1
    addne r1, r1, #1
    addne r1, r1, #1
    mov r0, r1
    bx lr

/* r0 = n >= 1 iterations: 2 + 2n instructions; cycles 1 + 2n + 2(n-1) taken-branch refills + (1 + 2) = 4n + 2. */
    .global loop
    .thumb_func
loop:
    mov r1, r0
1:  subs r1, r1, #1
    bne 1b
    bx lr

/* pushes 5 registers (20 bytes) and reserves 12 more: 32 bytes of stack */
    .global stack32
    .thumb_func
stack32:
    push {r4, r5, r6, r7, lr}
    sub sp, sp, #12
    movs r4, #7
    str r4, [sp, #0]
    add sp, sp, #12
    pop {r4, r5, r6, r7, pc}

/* writes out[0] = a + b, out[1] = a - b through the pointer in r2 (the API's calling shape) */
    .global add_sub
    .thumb_func
add_sub:
    adds r3, r0, r1
    str r3, [r2]
    subs r3, r0, r1
    str r3, [r2, #4]
    movs r0, #0
    bx lr
