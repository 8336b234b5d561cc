/* One instruction of each timing class, decoded by tests/target/test_cm3_counter.py::test_cycle_table. */
    .syntax unified
    .thumb
    .thumb_func
    .global timing_classes
timing_classes:
    adds r0, r1, r2
    mul r0, r1, r0
    mla r0, r1, r2, r3
    smull r0, r1, r2, r3
    smlal r0, r1, r2, r3
    sdiv r0, r1, r2
    ldr r0, [r1, #4]
    ldr r0, =0x12345678
    ldrd r0, r1, [r2]
    str r0, [r1]
    push {r4, r5, r6, r7, lr}
    pop {r4, r5, r6, r7, pc}
    bx lr
    .ltorg
