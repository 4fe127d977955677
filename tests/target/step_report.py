#!/usr/bin/python3
"""Runs a Cortex-M7 image under qemu with the step-count plugin and reports, for CI:

  * instructions per control step (median / p99 / max, start-up and steady state), the VFP
    share, instructions inside software double-precision helpers, and a cycle estimate from
    the instruction mix (Cortex-M7 timing model below, an estimate, not a measurement);
  * memory: flash and RAM per output section of the map file, the largest symbols, the
    painted-stack high-water mark the image measured, the static worst-case stack along the
    call graph (frame sizes from the linked code's prologues, cross-checked against the
    compiler's -fstack-usage files; call edges from the disassembly);
  * budgets: fails (exit 1) above the worst / median step budget, the flash budget, on a soft
    double helper in a float step, on the image's own verdict (command mismatch), and on the
    RAM budget if --enforce-ram.

Example (what ctest runs, see firmware/baremetal/CMakeLists.txt):
  tests/target/step_report.py --elf build/cortex-m7/firmware/baremetal/auv_baremetal.elf \\
      --map .../auv_baremetal.map --qemu qemu-system-arm --plugin .../libauv_step_count.so \\
      --nm arm-none-eabi-nm --objdump arm-none-eabi-objdump --su-dir build/cortex-m7 \\
      --precision double --worst-budget 2600000 --ram-budget 98304 --flash-budget 262144
"""
import argparse
import bisect
import os
import re
import subprocess
import sys

# Cortex-M7 timing model (cycles per instruction, single issue, caches/TCM hit, no stalls on
# dependencies). Integer and load/store: 1 (the M7 dual-issues many pairs, so this errs high;
# measured pairings: www.quinapalus.com/cm7cycles.html, STM32H730). Taken branches: 2 (M7
# branch predictor hides most; kept conservative). Integer divide: 12 (worst of 2..12, Cortex-M4
# TRM DDI 0439 table 3-1; M7 similar). VFP single precision: add/sub/mul 1, fused or chained
# multiply-add 3, divide and square root 14, register transfer and load/store 1 (Cortex-M4 TRM
# table 7-1 / ST AN4044 for FPv4-SP; FPv5 on the M7 is pipelined at least as well). Double
# precision on FPv5-D16: add/mul about twice the single-precision cost (2), fused 6, divide
# and square root 29 (the radix of the SP divider over a 53-bit significand; the DP figure of
# the same class of VFP divider, ARM1176 TRM DDI 0301 table 21-16). These figures are an
# estimate for budgeting, not a measurement: the DWT path in the image measures on a board.
CYCLES = {
    "alu": 1, "mul": 1, "div": 12, "ldst": 1, "branch": 2, "vfp_xfer": 1,
    "sp_add": 1, "sp_mul": 1, "sp_fma": 3, "sp_div": 14, "sp_sqrt": 14,
    "dp_add": 2, "dp_mul": 2, "dp_fma": 6, "dp_div": 29, "dp_sqrt": 29,
}
CORE_MHZ = 480  # STM32H743 (Nucleo-H743ZI) at full speed
VFP_CLASSES = ["vfp_xfer", "sp_add", "sp_mul", "sp_fma", "sp_div", "sp_sqrt",
               "dp_add", "dp_mul", "dp_fma", "dp_div", "dp_sqrt"]
DP_CLASSES = ["dp_add", "dp_mul", "dp_fma", "dp_div", "dp_sqrt"]

# Software double-precision arithmetic (libgcc) and double libm functions: on the SP-only FPU
# they run in integer code. Conversions (__aeabi_f2d, d2f, i2d, ...) are not arithmetic: the bus
# carries binary64 values, so encoding a message converts.
SOFT_DP = re.compile(
    r"^(__aeabi_(dadd|dsub|drsub|dmul|ddiv|dneg|dcmp\w*|cdcmp\w*|cdrcmp\w*)|"
    r"__(add|sub|mul|div|neg)df3|__(eq|ne|lt|le|gt|ge|un|cmp)df2|"
    r"(sin|cos|tan|asin|acos|atan|atan2|exp|log|log10|pow|sqrt|fmod|hypot|remainder|floor|"
    r"ceil|round|trunc|fabs|cbrt|expm1|log1p|sinh|cosh|tanh|nearbyint|rint|ldexp|frexp|scalbn)|"
    r"__ieee754_\w*[^f]|__kernel_\w*[^f])$")


def run(cmd, **kw):
    return subprocess.run(cmd, check=True, capture_output=True, text=True, **kw).stdout


def symbols(nm, elf):
    """name -> (address, size) of every sized symbol."""
    out = {}
    for line in run([nm, "-S", elf]).splitlines():
        parts = line.split()
        if len(parts) == 4:
            addr, size, _kind, name = parts
            out[name] = (int(addr, 16), int(size, 16))
    return out


def percentile(sorted_values, p):
    if not sorted_values:
        return 0
    k = min(len(sorted_values) - 1, max(0, int(round(p / 100.0 * (len(sorted_values) - 1)))))
    return sorted_values[k]


def read_steps(path):
    with open(path) as f:
        header = f.readline().split()
        rows = []
        for line in f:
            v = [int(x) for x in line.split()]
            rows.append(dict(zip(header, v)))
    return rows


def cycles_of(row):
    return sum(CYCLES[c] * row[c] for c in CYCLES)


def sections_from_map(path):
    """Output sections (name, address, size) from a GNU ld map file."""
    out = []
    pat = re.compile(r"^(\.[A-Za-z_][\w.]*)\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)")
    pending = None
    with open(path) as f:
        in_map = False
        for line in f:
            if line.startswith("Linker script and memory map"):
                in_map = True
                continue
            if not in_map:
                continue
            if pending is not None:  # long names put address and size on the next line
                m = re.match(r"^\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)", line)
                if m:
                    out.append((pending, int(m.group(1), 16), int(m.group(2), 16)))
                pending = None
                continue
            m = pat.match(line)
            if m:
                out.append((m.group(1), int(m.group(2), 16), int(m.group(3), 16)))
            elif re.match(r"^\.[A-Za-z_][\w.]*\s*$", line):
                pending = line.strip()
    return out


# ---- static stack: frames from prologues, calls from the disassembly -----------------------

REG_LIST = re.compile(r"\{([^}]*)\}")


def count_regs(text):
    n = 0
    for item in text.split(","):
        item = item.strip()
        m = re.match(r"^([rsd])(\d+)-[rsd](\d+)$", item)
        if m:
            n += int(m.group(3)) - int(m.group(2)) + 1
        elif item:
            n += 1
    return n


def parse_disassembly(objdump, elf):
    """function -> dict(frame, calls:set, indirect:bool, dynamic:bool)."""
    funcs = {}
    cur = None
    head = 0
    movw = {}
    text = run([objdump, "-d", "--no-show-raw-insn", elf])
    for line in text.splitlines():
        m = re.match(r"^([0-9a-f]+) <(.+)>:$", line)
        if m:
            cur = m.group(2)
            funcs[cur] = {"frame": 0, "calls": set(), "indirect": False, "dynamic": False}
            head = 0
            movw = {}
            continue
        if cur is None:
            continue
        m = re.match(r"^\s+[0-9a-f]+:\s+(\S+)\s*(.*)$", line)
        if not m:
            continue
        op, args = m.group(1), m.group(2)
        f = funcs[cur]
        head += 1
        if head <= 16:  # prologue
            if op in ("push", "push.w") or (op.startswith("stmdb") and args.startswith("sp!")):
                rl = REG_LIST.search(args)
                if rl:
                    f["frame"] += 4 * count_regs(rl.group(1))
            elif op == "vpush":
                rl = REG_LIST.search(args)
                if rl:
                    regs = count_regs(rl.group(1))
                    f["frame"] += (8 if "d" in rl.group(1) else 4) * regs
            elif op.startswith("sub") and re.match(r"^sp,\s*(sp,\s*)?#", args):
                f["frame"] += int(re.search(r"#(\d+)", args).group(1))
            elif op.startswith("movw"):
                mm = re.match(r"^(r\d+|ip),\s*#(\d+)", args)
                if mm:
                    movw[mm.group(1)] = int(mm.group(2))
            elif op.startswith("movt"):
                mm = re.match(r"^(r\d+|ip),\s*#(\d+)", args)
                if mm and mm.group(1) in movw:
                    movw[mm.group(1)] += int(mm.group(2)) << 16
            elif op.startswith("mov") and re.match(r"^(r\d+|ip),\s*#(\d+)", args):
                mm = re.match(r"^(r\d+|ip),\s*#(\d+)", args)
                movw[mm.group(1)] = int(mm.group(2))
            elif op.startswith("sub") and re.match(r"^sp,\s*(sp,\s*)?(r\d+|ip)$", args):
                reg = re.match(r"^sp,\s*(sp,\s*)?(r\d+|ip)$", args).group(2)
                f["frame"] += movw.get(reg, 0)
        if head > 16 and op.startswith("sub") and re.match(r"^sp,\s*(sp,\s*)?(r\d+|ip)$", args):
            f["dynamic"] = True
        t = re.search(r"<([^>+]+)(\+0x[0-9a-f]+)?>", args)
        if op in ("bl", "blx") and t and not args.startswith("r"):
            f["calls"].add(t.group(1))
        elif op in ("blx",) and args.startswith(("r", "ip", "lr")):
            f["indirect"] = True
        elif (op.startswith("b.") or op == "b" or op.startswith("b.w") or
              re.match(r"^b(eq|ne|cs|cc|mi|pl|vs|vc|hi|ls|ge|lt|gt|le|al)?(\.w|\.n)?$", op)):
            if t and t.group(1) != cur and t.group(2) is None:
                f["calls"].add(t.group(1))  # tail call
        elif op == "bx" and not args.startswith("lr"):
            f["indirect"] = True
    return funcs


def worst_stack(funcs, root):
    """Largest frame sum along any call path from root; flags recursion and indirect calls."""
    memo = {}
    notes = set()

    def go(name, stack):
        if name in memo:
            return memo[name]
        if name in stack:
            notes.add("recursion through " + name)
            return (0, [])
        f = funcs.get(name)
        if f is None:
            return (0, [])
        if f["indirect"]:
            notes.add("indirect call in " + name)
        if f["dynamic"]:
            notes.add("dynamic stack in " + name)
        best = (0, [])
        stack.add(name)
        for c in f["calls"]:
            r = go(c, stack)
            if r[0] > best[0]:
                best = r
        stack.discard(name)
        memo[name] = (f["frame"] + best[0], [name] + best[1])
        return memo[name]

    total, path = go(root, set())
    return total, path, sorted(notes)


def su_frames(su_dir):
    out = []
    for root, _dirs, files in os.walk(su_dir):
        for fn in files:
            if fn.endswith(".su"):
                with open(os.path.join(root, fn)) as f:
                    for line in f:
                        parts = line.rstrip("\n").split("\t")
                        if len(parts) == 3:
                            out.append((int(parts[1]), parts[2], parts[0]))
    return sorted(out, reverse=True)


def su_name(field):
    """'dir/file.hpp:31:6:decl' -> 'file.hpp:31 decl' (GCC cuts long template declarations)."""
    m = re.match(r"^(.*?):([0-9]+):[0-9]+:(.*)$", field)
    if not m:
        return field[:80]
    return f"{os.path.basename(m.group(1))}:{m.group(2)} {m.group(3)[:60]}"


def print_profile(path, syms, top):
    """Instructions executed in steps per function (own code, inlined callees included), from
    the plugin's per-block counts."""
    funcs = sorted((v[0] & ~1, v[1], k) for k, v in syms.items() if v[1] > 0)
    starts = [f[0] for f in funcs]
    per = {}
    total = 0
    with open(path) as f:
        for line in f:
            addr, n = (int(x, 0) for x in line.split())
            total += n
            i = bisect.bisect_right(starts, addr) - 1
            name = funcs[i][2] if i >= 0 and addr < funcs[i][0] + funcs[i][1] else "?"
            per[name] = per.get(name, 0) + n
    best = sorted(per.items(), key=lambda kv: -kv[1])[:top]
    names = demangle([k for k, _n in best])
    print(f"\nInstructions per function (all steps, {total:,}; own code with its inlined callees):")
    for (_k, n), name in zip(best, names):
        print(f"  {n:>12,} {100.0 * n / total:5.1f}%  {name[:110]}")


def demangle(names):
    try:
        return run(["c++filt"], input="\n".join(names)).splitlines()
    except (OSError, subprocess.CalledProcessError):
        return names


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--elf", required=True)
    ap.add_argument("--map", required=True)
    ap.add_argument("--qemu", required=True)
    ap.add_argument("--plugin", required=True)
    ap.add_argument("--nm", required=True)
    ap.add_argument("--objdump", required=True)
    ap.add_argument("--su-dir", required=True)
    ap.add_argument("--out", required=True, help="per-step counts written here")
    ap.add_argument("--precision", choices=["double", "float"], required=True)
    ap.add_argument("--worst-budget", type=int, default=0)
    ap.add_argument("--median-budget", type=int, default=0)
    ap.add_argument("--flash-budget", type=int, default=0)
    ap.add_argument("--ram-budget", type=int, default=0)
    ap.add_argument("--enforce-ram", action="store_true")
    ap.add_argument("--enforce-steps", action="store_true",
                    help="fail on the instruction budgets and on double arithmetic in a float step")
    ap.add_argument("--enforce-worst-step", action="store_true",
                    help="fail on the worst-step budget (the median budget is only reported)")
    ap.add_argument("--enforce-float-clean", action="store_true",
                    help="fail on double arithmetic (software helpers or DP VFP) in a float step")
    ap.add_argument("--table-symbol", default="", help="replay table, excluded from product flash")
    ap.add_argument("--caps", action="store_true",
                    help="worst-case image (cold starts, solver at caps): worst budget only")
    ap.add_argument("--startup-steps", type=int, default=10)
    ap.add_argument("--profile", type=int, default=0, metavar="N",
                    help="also print the N functions that executed the most instructions")
    a = ap.parse_args()
    failures = []
    todo = []

    syms = symbols(a.nm, a.elf)
    for need in ("auv_step_begin", "auv_step_end"):
        if need not in syms:
            print(f"step_report: {a.elf}: no symbol {need}", file=sys.stderr)
            return 2
    plugin_args = [f"begin={syms['auv_step_begin'][0]:#x}", f"end={syms['auv_step_end'][0]:#x}",
                   f"out={a.out}"]
    soft = sorted((v[0] & ~1, (v[0] & ~1) + v[1], k) for k, v in syms.items()
                  if SOFT_DP.match(k) and v[1] > 0)
    plugin_args += [f"soft={lo:#x}-{hi:#x}" for lo, hi, _ in soft[:64]]
    if a.profile:
        plugin_args.append(f"profile={a.out}.profile")
    cmd = [a.qemu, "-M", "mps2-an500", "-nographic", "-semihosting", "-monitor", "none",
           "-serial", "none", "-kernel", a.elf, "-plugin", a.plugin + "," + ",".join(plugin_args)]
    print("step_report: " + " ".join(cmd[:10]) + " -plugin <libauv_step_count.so,...>")
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=540)
    image_out = proc.stdout + proc.stderr  # semihosting console output arrives on stderr
    print(image_out.rstrip())
    if proc.returncode != 0:
        failures.append(f"the image exited with {proc.returncode}")

    if a.profile:
        print_profile(a.out + ".profile", syms, a.profile)
    rows = read_steps(a.out)
    if not rows:
        failures.append("no control step was counted")
        rows = [dict((c, 0) for c in list(CYCLES) + ["soft_dp", "total"])]

    # ---- per-step table ----
    def stats(sel, title):
        tot = sorted(r["total"] for r in sel)
        cyc = sorted(cycles_of(r) for r in sel)
        worst = max(sel, key=lambda r: r["total"])
        vfp_all = sum(sum(r[c] for c in VFP_CLASSES) for r in sel)
        ins_all = sum(r["total"] for r in sel)
        share = 100.0 * vfp_all / ins_all if ins_all else 0.0
        wshare = 100.0 * sum(worst[c] for c in VFP_CLASSES) / worst["total"] if worst["total"] else 0
        print(f"  {title:<22} {len(sel):>5} {percentile(tot, 50):>10,} {percentile(tot, 99):>10,} "
              f"{tot[-1]:>10,} {share:>6.1f}% {wshare:>6.1f}% "
              f"{percentile(cyc, 50) / CORE_MHZ:>8.0f} {cyc[-1] / CORE_MHZ:>8.0f}")
        return tot, cyc

    label = "cold start at every step, solver at caps" if a.caps else "paper replay"
    print(f"\nInstructions per control step, {a.precision} build ({label}; qemu TCG plugin):")
    print(f"  {'steps':<22} {'n':>5} {'median':>10} {'p99':>10} {'max':>10} {'VFP':>7} "
          f"{'VFP@max':>7} {'est.us50':>8} {'est.usmax':>8}")
    tot, cyc = stats(rows, "all")
    if len(rows) > a.startup_steps:
        stats(rows[:a.startup_steps], f"start-up ({a.startup_steps} steps)")
        stats(rows[a.startup_steps:], "after start-up")
    worst = max(rows, key=lambda r: r["total"])
    mix = ", ".join(f"{c} {worst[c]:,}" for c in CYCLES if worst[c])
    print(f"  worst step {worst['step']}: {mix}")
    print(f"  cycles (estimate, model in tests/target/step_report.py): median {percentile(cyc, 50):,}, "
          f"max {cyc[-1]:,} = {cyc[-1] / CORE_MHZ:.0f} us at {CORE_MHZ} MHz")
    soft_max = max(r["soft_dp"] for r in rows)
    dp_max = max(sum(r[c] for c in DP_CLASSES) for r in rows)
    print(f"  in double-precision helpers (libgcc __aeabi_d*, double libm): max {soft_max:,} per "
          f"step; DP VFP instructions: max {dp_max:,} per step")
    steps_sink = failures if a.enforce_steps else todo
    worst_sink = failures if (a.enforce_steps or a.enforce_worst_step) else todo
    clean_sink = failures if (a.enforce_steps or a.enforce_float_clean) else todo
    if a.precision == "float":
        if soft_max != 0:
            clean_sink.append(f"float step runs {soft_max} instructions in software double helpers")
        if dp_max != 0:
            clean_sink.append(f"float step runs {dp_max} double-precision VFP instructions")
    if a.worst_budget and tot[-1] > a.worst_budget:
        worst_sink.append(f"worst step ({label}) {tot[-1]:,} instructions > budget {a.worst_budget:,}")
    if a.median_budget and not a.caps and percentile(tot, 50) > a.median_budget:
        steps_sink.append(f"median step {percentile(tot, 50):,} > budget {a.median_budget:,}")
    print(f"  budgets: worst <= {a.worst_budget:,}" +
          (f", median <= {a.median_budget:,}" if a.median_budget and not a.caps else ""))

    # ---- memory ----
    secs = sections_from_map(a.map)
    print("\nMemory (map file " + os.path.basename(a.map) + "):")
    flash = ram = 0
    data = bss = stack_res = 0
    for name, addr, size in secs:
        region = "flash" if addr < 0x20000000 else "RAM"
        if size == 0 or name.startswith((".debug", ".comment", ".ARM.attributes")):
            continue  # not loaded into the target
        print(f"  {name:<14} {region:<5} {addr:#010x} {size:>9,} B")
        if region == "flash":
            flash += size
        if name == ".data":
            data = size
            flash += size  # initial values are stored in flash
        elif name == ".bss":
            bss = size
        elif name == ".stack":
            stack_res = size
    table = syms[a.table_symbol][1] if a.table_symbol in syms else 0
    product_flash = flash - table
    print(f"  flash {flash:,} B, of which the replay recording {table:,} B: product {product_flash:,} B"
          f" (budget {a.flash_budget:,} B)")
    if a.flash_budget and product_flash > a.flash_budget:
        failures.append(f"flash {product_flash:,} B > budget {a.flash_budget:,} B")

    m_init = re.search(r"init_high_water_bytes=(\d+)", image_out)
    m_run = re.search(r"run_high_water_bytes=(\d+)", image_out)
    if not m_init or not m_run:
        failures.append("the image printed no stack high-water mark")
    hw_init = int(m_init.group(1)) if m_init else 0
    hw_run = int(m_run.group(1)) if m_run else 0
    hw = max(hw_init, hw_run)
    print(f"  stack high-water (painted, measured in qemu): init {hw_init:,} B, running "
          f"(frames + steps) {hw_run:,} B")
    margin = max(4096, hw // 4)
    ram = data + bss + hw + margin
    print(f"  RAM: .data {data:,} + .bss {bss:,} + stack high-water {hw:,} (painted, measured in "
          f"qemu) + margin {margin:,} (25 %, at least 4 KiB) = {ram:,} B "
          f"({'budget ' + format(a.ram_budget, ',') + ' B' if a.ram_budget else 'no budget'});"
          f" stack reserved {stack_res:,} B")
    if a.ram_budget and ram > a.ram_budget:
        msg = f"RAM {ram:,} B > budget {a.ram_budget:,} B"
        (failures if a.enforce_ram else todo).append(msg)
    linked = data + bss + stack_res
    print(f"  RAM as linked: .data + .bss + stack reserved = {linked:,} B")
    if a.ram_budget and linked > a.ram_budget:
        msg = f"RAM as linked {linked:,} B > budget {a.ram_budget:,} B"
        (failures if a.enforce_ram else todo).append(msg)
    if stack_res < hw + margin:
        failures.append(f"stack reserved {stack_res:,} B < high-water {hw:,} + margin {margin:,} B")

    big = sorted(((v[1], k) for k, v in syms.items() if v[1] > 0), reverse=True)[:12]
    names = demangle([k for _s, k in big])
    print("  largest symbols:")
    for (size, _k), n in zip(big, names):
        print(f"    {size:>9,} B  {n[:100]}")

    funcs = parse_disassembly(a.objdump, a.elf)
    for root in ("reset_handler", "_ZN3auv10VehicleApp4stepEy", "_ZN3auv10VehicleApp4initERKNS_9AppConfigE"):
        if root not in funcs:
            continue
        total, path, notes = worst_stack(funcs, root)
        pretty = demangle(path[:8])
        print(f"  static stack from {demangle([root])[0]}: {total:,} B along "
              + " > ".join(p.split("(")[0] for p in pretty) + (" > ..." if len(path) > 8 else ""))
        if notes:
            print("    (" + "; ".join(notes[:6]) + ")")
    su = su_frames(a.su_dir)
    if su:
        dyn = [s for s in su if "dynamic" in s[1]]
        print("  largest frames per -fstack-usage: " +
              "; ".join(f"{s[0]:,} B {su_name(s[2])}" for s in su[:4]) +
              (f"; {len(dyn)} dynamic" if dyn else "; none dynamic"))

    if todo:
        print("\nTODO (reported, not enforced): " + "; ".join(todo))
    if failures:
        print("\nstep_report: FAIL: " + "; ".join(failures))
        return 1
    print("\nstep_report: PASS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
