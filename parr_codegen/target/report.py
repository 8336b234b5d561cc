"""The bench's table, as Markdown for BENCHMARKS.md and the terminal (no dates: the file is reproducible)."""

from __future__ import annotations

from dataclasses import dataclass

from parr_codegen.fixedpoint.passes import DESCRIPTIONS
from parr_codegen.target.bench import (
    BOUND_TARGET_NM,
    CORE_MHZ,
    FLASH_TARGET,
    RAM_TARGET,
    STACK_TARGET,
    TARGETS,
    TRACK_STATE_TARGET,
    TRACK_SERVO_TARGET,
    TRACK_TARGET,
    PassReport,
    VariantReport,
)
from parr_codegen.target.jacobian_bench import RATIO_BUDGET
from parr_codegen.target.timing import CYCLE_ASSUMPTIONS

REPRODUCE = "make bench   # = python -m parr_codegen bench --out BENCHMARKS.md"


@dataclass(frozen=True)
class BenchMeta:
    n_points: int
    seed: int
    compiler: str
    emulator: str
    generator_version: str
    cflags: str


def _f(x: float, digits: int = 1) -> str:
    return "n/a" if x != x else f"{x:,.{digits}f}"  # x != x: NaN, no call inside the domain


def function_table(reports: list[VariantReport]) -> list[str]:
    head = ("| variant | function | calls in cal. domain | mean instr (in domain) | max | mean instr (all) | max "
            f"| est. cycles mean / max | est. us @ {CORE_MHZ} MHz | stack B (measured) | max err nm |")
    rows = [head, "|" + "---|" * 11]
    for r in reports:
        for f in r.functions:
            rows.append(f"| {r.numeric} | `{f.function}` | {f.in_domain}/{f.calls} | {_f(f.mean_in_domain)} "
                        f"| {f.max_in_domain:,} | {_f(f.mean_all)} | {f.max_all:,} "
                        f"| {_f(f.cycles_mean, 0)} / {f.cycles_max:,} | {_f(f.cycles_mean / CORE_MHZ, 2)} "
                        f"| {f.stack_bytes} | {_f(f.max_error_nm)} |")
    return rows


def jacobian_lines(reports: list[VariantReport]) -> list[str]:
    """parr_jacobian per variant, next to the same build's parr_ik at the same poses (none: no section)."""
    rows = [r for r in reports if r.jacobian is not None]
    if not rows:
        return []
    out = ["## `parr_jacobian`: d l_i / d angle_k", "",
           "Called at `parr_ik`'s points; a call counts where it returns `PARR_OK` (the same reach test as "
           "`parr_ik`). Errors are max |jac - J| over those calls, J from the robot's own derivative in float64 "
           "(kinematics/jacobian.py) at the same quantised angles. The ratio divides by the same build's `parr_ik` "
           "at the same poses.", "",
           "| variant | calls OK | mean instr | max | x parr_ik | code B (own) | max err nm/deg | proven bound nm/deg |",
           "|" + "---|" * 8]
    for r in rows:
        j = r.jacobian
        assert j is not None
        c = j.count
        bound = str(j.bound_nm_per_deg) if j.bound_nm_per_deg >= 0 else "none (unproven baseline)"
        out.append(f"| {r.numeric} | {c.calls} | {_f(c.mean)} | {c.max:,} | {_f(c.ratio, 2)} | {c.code_bytes:,} "
                   f"| {_f(j.max_error_nm_per_deg, 2)} | {bound} |")
    fixed = next((r.jacobian for r in rows if r.numeric == "fixed"), None)
    if fixed is not None:
        ok = fixed.count.ratio <= RATIO_BUDGET
        out += ["", f"- fixed `parr_jacobian`: {_f(fixed.count.ratio, 2)} x `parr_ik`'s instructions, budget "
                    f"<= {RATIO_BUDGET:g} x: **{'met' if ok else 'NOT met'}**"]
    return out + [""]


#: per function of the rates family the bench calls with further arguments: its section's title, what the
#: further arguments are, what its error is measured against, and the unit of its error and bound
CALL_SECTIONS = {
    "parr_ik_rates": ("leg lengths and leg speeds", "angle rates", "J w", "nm/s"),
    "parr_joint_torques": ("joint torques of the actuators' efforts", "leg forces and a servo torque",
                           "(J_SI^T force + e_gamma servo_torque)", "uN m"),
}


def call_lines(reports: list[VariantReport]) -> list[str]:
    """parr_ik_rates per variant, next to the same build's parr_ik at the same poses."""
    out: list[str] = []
    for name, (title, extra, truth, unit) in CALL_SECTIONS.items():
        rows = [(r, c) for r in reports for c in r.calls if c.function == name]
        if not rows:
            continue
        out += [f"## `{name}`: {title}", "",
                f"Called at `parr_ik`'s points with {extra} drawn uniformly within a third of their limits (seeded); a "
                "call counts where it writes (`PARR_OK`, or `PARR_OVER_LIMIT` where `parr_ik_rates` finds a leg passing "
                f"`actuator.max_speed_mm_s`). Errors are max |output - {truth}| over those calls, J from the robot's "
                "own derivative in float64 (kinematics/jacobian.py) at the same quantised arguments. The ratio divides "
                "by the same build's `parr_ik` at the same poses.", "",
                f"| variant | calls written | of which over the limit | mean instr | max | x parr_ik | code B (own) "
                f"| max err {unit} | proven bound {unit} |", "|" + "---|" * 9]
        for r, j in rows:
            c = j.count
            bound = str(j.bound) if j.bound >= 0 else "none (unproven baseline)"
            out.append(f"| {r.numeric} | {c.calls} | {c.over_limit} | {_f(c.mean)} | {c.max:,} | {_f(c.ratio, 2)} "
                       f"| {c.code_bytes:,} | {_f(j.max_error, 2)} | {bound} |")
        fixed = next((j for r, j in rows if r.numeric == "fixed"), None)
        if fixed is not None:
            ok = fixed.count.ratio <= RATIO_BUDGET
            out += ["", f"- fixed `{name}`: {_f(fixed.count.ratio, 2)} x `parr_ik`'s instructions, budget "
                        f"<= {RATIO_BUDGET:g} x: **{'met' if ok else 'NOT met'}**"]
        out.append("")
    return out


def size_table(reports: list[VariantReport]) -> list[str]:
    rows = ["| variant | generated .text+.rodata B | generated .data+.bss B | flash incl. libgcc/libm B "
            "| stack B (-fstack-usage, generated only) | parr_track_t B | PARR_ERROR_BOUND_NM |", "|" + "---|" * 7]
    for r in reports:
        bound = str(r.error_bound_nm) if r.numeric == "fixed" else "none (unproven baseline)"
        rows.append(f"| {r.numeric} | {r.object_code:,} | {r.object_ram} | {r.linked_code:,} | {r.static_stack} "
                    f"| {r.track_state_bytes} | {bound} |")
    return rows


def mix_lines(reports: list[VariantReport], top: int = 8) -> list[str]:
    fixed = next(r for r in reports if r.numeric == "fixed")
    out = []
    for f in fixed.functions:
        parts = ", ".join(f"{cls} {n:.1f}" for cls, n in f.mix[:top])
        out.append(f"- `{f.function}` ({_f(f.mean_all)}): {parts}")
    return out


def profile_lines(reports: list[VariantReport]) -> list[str]:
    fixed = next(r for r in reports if r.numeric == "fixed")
    f = next(x for x in fixed.functions if x.function == "parr_ik")
    rows = ["| part of `parr_ik` | mean instructions per call |", "|---|---|"]
    rows += [f"| {part} | {n:.1f} |" for part, n in f.parts]
    rows.append(f"| total | {sum(n for _, n in f.parts):.1f} |")
    return rows


def pass_lines(passes: list[PassReport]) -> list[str]:
    full = passes[0]
    rows = ["| lowering | what the pass does | `parr_ik` instructions | saved by the pass | "
            "PARR_ERROR_BOUND_IK_NM | generated .text+.rodata B |", "|---|---|---|---|---|---|"]
    for p in passes:
        if p.name == "all on":
            what, saved = "every pass on (what `generate` emits)", ""
        elif p.name == "all off":
            what, saved = "every pass off (the plain lowering)", f"{p.instructions - full.instructions:.1f} (all)"
        else:
            what, saved = DESCRIPTIONS[p.name], f"{p.instructions - full.instructions:.1f}"
        label = p.name if p.name in ("all on", "all off") else f"without `{p.name}`"
        rows.append(f"| {label} | {what} | {p.instructions:.1f} | {saved} | {p.bound_nm} | {p.code_bytes:,} |")
    return rows


def target_lines(reports: list[VariantReport]) -> list[str]:
    fixed = next(r for r in reports if r.numeric == "fixed")
    out = []
    for f in fixed.functions:
        if f.function == "parr_ik_track":
            target = TRACK_SERVO_TARGET if fixed.track_servo else TRACK_TARGET
            ok = f.max_all <= target and fixed.track_state_bytes <= TRACK_STATE_TARGET
            servo = " (legs and servo)" if fixed.track_servo else ""
            out.append(f"- `parr_ik_track`{servo}: at most {f.max_all:,} instructions in any call of the path "
                       f"(mean {_f(f.mean_all)}), state {fixed.track_state_bytes} B; target <= {target} "
                       f"instructions and <= {TRACK_STATE_TARGET} B: **{'met' if ok else 'NOT met'}**")
            if fixed.track_servo:
                ok = f.max_servo_error_udeg <= fixed.servo_bound_udeg
                out.append(f"- `parr_ik_track`'s `*servo`: max |C - exact servo model| = "
                           f"{f.max_servo_error_udeg:.2f} udeg along the path, proven bound "
                           f"`PARR_ERROR_BOUND_IK_TRACK_SERVO_UDEG` = {fixed.servo_bound_udeg} udeg: "
                           f"**{'within' if ok else 'NOT within'}**")
            continue
        limit = TARGETS[f.function]
        verdict = "met" if f.mean_in_domain <= limit else "NOT met"
        out.append(f"- `{f.function}`: {_f(f.mean_in_domain)} mean instructions in the calibration domain, "
                   f"target <= {limit}: **{verdict}**")
    ik_bound = fixed.function_bounds_nm.get("parr_ik", fixed.error_bound_nm)
    stack = max(f.stack_bytes for f in fixed.functions)
    for what, value, limit in (("`PARR_ERROR_BOUND_IK_NM`", ik_bound, BOUND_TARGET_NM),
                               ("flash of all functions (B)", fixed.linked_code, FLASH_TARGET),
                               ("static RAM (B)", fixed.object_ram, RAM_TARGET),
                               ("stack, measured (B)", stack, STACK_TARGET)):
        out.append(f"- {what}: {value:,}, limit <= {limit:,}: **{'met' if value <= limit else 'NOT met'}**")
    return out


def render(reports: list[VariantReport], meta: BenchMeta, passes: list[PassReport] | None = None) -> str:
    lines = [
        "# Benchmarks: the generated kinematics on an emulated Cortex-M3",
        "",
        "Written by `parr-codegen bench`; do not edit. Reproduce with:",
        "",
        "```sh",
        REPRODUCE,
        "```",
        "",
        f"Each API function is called at {meta.n_points} uniform random points of the MAW (seed {meta.seed}) in "
        f"unicorn's Cortex-M3 ({meta.emulator}); executed instructions are counted per call, including "
        "instructions skipped inside IT blocks (the core issues them). A call is *in the calibration "
        "domain* when it returns `PARR_OK`: for a single-axis function inside its domain, for `parr_ik` inside the "
        "actuators' reach (about a fifth of the MAW box is beyond it: `PARR_OUT_OF_REACH`). Errors are max |C - "
        "mpmath reference| over the calls that wrote `len`, both legs, at the same quantised inputs. `parr_ik_track` is called along one path on one state from `parr_track_init`: "
        "an isokinetic DO/PL cycle and an IN/EV cycle (+-14 deg at 10 deg/s, 100 Hz ticks), then a combined "
        "random walk with reversals; its errors are against the float64 reference of the calibration's model "
        "(kinematics/track_reference.py). The float32/float64 rows are the same kinematics emitted by the same "
        "generator "
        "(`--numeric`), compiled soft-float with newlib's libm.",
        "",
        f"Generator {meta.generator_version}; compiler {meta.compiler}; flags `{meta.cflags}`.",
        "",
        "## Instructions per call",
        "",
        *function_table(reports),
        "",
        f"Cycles are an **{CYCLE_ASSUMPTIONS}** (Cortex-M3 TRM instruction timings), not a measurement. "
        f"The microseconds divide them by {CORE_MHZ} MHz; at that clock the STM32F103's flash runs with 2 wait "
        "states, partly hidden by its prefetch buffer, so a real call takes somewhat longer.",
        "",
        *jacobian_lines(reports),
        *call_lines(reports),
        "## Size, static RAM, stack",
        "",
        *size_table(reports),
        "",
        "## Targets for the fixed-point code",
        "",
        *target_lines(reports),
        "",
        "## Where the fixed-point instructions go",
        "",
        "Mean executed instructions per call by kind, all calls (`ldr-literal`: a constant loaded from the "
        "literal pool; `stmdb`/`pop`: saving and restoring callee-saved registers).",
        "",
        *mix_lines(reports),
        "",
        "## Where `parr_ik`'s instructions go",
        "",
        "Executed instructions per call attributed to the lines of the generated C through the DWARF line table "
        "of a `-g` build (the same code; an inlined helper counts for the line that calls it): the sin/cos "
        "kernels, l^2 = E +- O, the two square roots, the MAW range checks, and entry/exit (prologue, stores, "
        "return).",
        "",
        *profile_lines(reports),
        "",
    ]
    if passes:
        lines += [
            "## What each lowering pass buys",
            "",
            f"`parr_ik` regenerated with one pass switched off (`Passes.without`), counted over the first "
            f"{passes[0].calls} points; \"saved\" is the count without the pass minus the count with all passes.",
            "",
            *pass_lines(passes),
            "",
        ]
    return "\n".join(lines)
