#!/usr/bin/env python3
"""Collects the M7 benchmark images' output (bench/m7/run.sh) into results.json and prints the
table beside DESIGN.md section 3's targets. Instruction counts are guest instructions under
QEMU -icount shift=0, not cycles.

usage: report.py images.txt RAW_DIR results.json [--plots] [--peers manifest.json]"""
import json
import os
import re
import sys

# DESIGN.md section 3 (targets), keyed by (kind, n, q, scalar); RAM in bytes.
TARGETS = {
    ("controller", 3, 3, "double"): {"warm_mean": 2500, "warm_worst": 8000, "static_ram": 4096},
    ("controller", 8, 6, "double"): {"warm_worst": 200000, "static_ram": 32768},
}
TEENSY_RAM = 512 * 1024  # Teensy 4.1: ITCM + DTCM share 512 KB (OCRAM another 512 KB)


def load(images, raw):
    rows = {}
    for image in images:
        out = open(os.path.join(raw, image + ".out"), errors="replace").read()
        rc = int(open(os.path.join(raw, image + ".rc")).read().strip() or -1)
        sizes = dict(line.split() for line in open(os.path.join(raw, image + ".size")) if line.strip())
        m = re.search(r"^BENCH (\{.*\})\s*$", out, re.M)
        r = json.loads(m.group(1)) if m else {"kind": "failed"}
        r["image"] = image
        r["exit"] = rc
        r["data_bytes"] = int(sizes.get(".data", 0))
        r["bss_bytes"] = int(sizes.get(".bss", 0))
        s = re.search(r"stack high-water (\d+) of (\d+) bytes", out)
        if s:
            r["stack_total_bytes"] = int(s.group(1))  # from the stack top, since the last repaint
        if not m:
            r["error"] = out.strip().splitlines()[-3:]
        rows[image] = r
    base = {}
    for r in rows.values():
        if r["kind"] == "baseline":
            base[(r["q"], r["scalar"])] = r
    for r in rows.values():
        if r["kind"] in ("osqp", "tinympc"):
            r.setdefault("scalar", "double")
        if r["kind"] in ("controller", "controller_identical", "discrete", "keepout", "osqp", "tinympc"):
            b = base.get((r["q"], r["scalar"]))
            if b:
                r["static_ram_bytes"] = r["data_bytes"] + r["bss_bytes"] - b["data_bytes"] - b["bss_bytes"]
                r["stack_step_net_bytes"] = r["stack_step_bytes"] - b["stack_step_bytes"]
                # static + the larger stack figure + (TinyMPC) the heap's high-water mark
                r["ram_total_bytes"] = r["static_ram_bytes"] + max(
                    r["stack_step_net_bytes"], r["stack_configure_bytes"]) + r.get("heap_peak_bytes", 0)
    return list(rows.values())


def horizon_of(r):
    """Horizon in control periods: the Controller's image option, the peers' samples."""
    return r.get("horizon_p", 20) if r["kind"] == "controller" else r.get("p")


def peers_table(results):
    """mpc3 Controller<3,3> against DiscreteMpc, OSQP's and TinyMPC's generated code, per horizon."""
    ctl = {horizon_of(r): r for r in results
           if r["kind"] == "controller" and r["n"] == 3 and r["q"] == 3 and r["scalar"] == "double"}
    by = {}
    for r in results:
        if r["kind"] in ("discrete", "osqp", "tinympc") and r["q"] == 3 and r["scalar"] == "double":
            by.setdefault(r["kind"], {})[r["p"]] = r
    names = {"discrete": "mpc3 DiscreteMpc", "osqp": "OSQP generated C", "tinympc": "TinyMPC generated C++"}
    print("\nPeers on the M7, q = 3, horizon N control periods (0.5 s): guest instructions per warm step "
          "(mean / worst, NOT cycles), RAM = static + stack + heap, and the ratio peer / mpc3 "
          "Controller<3,3> of the same horizon (mpc3's own figure where its image exists).\n")
    print("| N | contender | mean | worst | iterations mean/max | not optimal | RAM | heap | heap calls/step | "
          "mean / mpc3 | worst / mpc3 | RAM / mpc3 | fits 512 KB | closed-loop cost |")
    print("|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|")
    ns = sorted({p for d in by.values() for p in d} | set(ctl))
    for n in ns:
        ref = ctl.get(n) or ctl.get(20)
        rows = [("mpc3 Controller<3,3>" + ("" if n in ctl else " (horizon 10 s)"), ctl.get(n))]
        rows += [(names[k], by[k].get(n)) for k in ("discrete", "osqp", "tinympc") if k in by]
        for name, r in rows:
            if not r:
                continue
            ram = r.get("ram_total_bytes")
            fits = "yes" if ram is not None and ram <= TEENSY_RAM else "NO"
            def ratio(a, b):
                return f"{a / b:,.0f}×" if a and b else "-"
            if r.get("steps", 400) < 10:
                name += f" (RAM only: {r['steps']} steps)"
            print(f"| {n} | {name} | {fmt(r['warm_mean_instructions'])} | {fmt(r['warm_worst_instructions'])} | "
                  f"{r['warm_mean_iterations']:.1f} / {r['warm_max_iterations']} | {r.get('not_optimal_warm')} | "
                  f"{fmt(ram)} | {fmt(r.get('heap_peak_bytes', 0))} | {r.get('heap_calls_per_warm_step', 0):,.0f} | "
                  f"{ratio(r['warm_mean_instructions'], ref and ref['warm_mean_instructions'])} | "
                  f"{ratio(r['warm_worst_instructions'], ref and ref['warm_worst_instructions'])} | "
                  f"{ratio(ram, ref and ref.get('ram_total_bytes'))} | {fits} | {r.get('closed_loop_cost', 0):.4f} |")


def fmt(x):
    return "-" if x is None else f"{x:,.0f}"


def table(results):
    ctl = sorted((r for r in results if r["kind"] in ("controller", "controller_identical")),
                 key=lambda r: (r["scalar"] != "double", r["n"], r["q"], r["kind"]))
    dmp = sorted((r for r in results if r["kind"] == "discrete"),
                 key=lambda r: (r["scalar"] != "double", r["q"], r["p"]))
    ko = sorted((r for r in results if r["kind"] == "keepout"),
                key=lambda r: (r["scalar"] != "double", r["n"]))
    peers = sorted((r for r in results if r["kind"] in ("osqp", "tinympc")), key=lambda r: (r["kind"], r["p"]))
    head = ("| configuration | warm mean | warm median | warm worst | cold worst | iter/step warm | "
            "static RAM B | stack step B | stack configure B | target |")
    print("Guest instructions per step() under QEMU -icount shift=0 (instructions, NOT cycles); "
          "RAM in bytes.\n")
    print(head)
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---|")
    for r in ctl + dmp + ko + peers:
        if r["kind"] in ("osqp", "tinympc"):
            name = f"{'OSQP generated C' if r['kind'] == 'osqp' else 'TinyMPC generated C++'}, P = {r['p']}"
            key = None
        elif r["kind"] in ("controller", "controller_identical"):
            name = f"Controller<{r['n']},{r['q']},{r['scalar']}>"
            if r["kind"] == "controller_identical":
                name = f"Controller<{r['n']},{r['q']},{r['scalar']},0,true> (identical axes)"
            if r.get("horizon_p", 20) != 20:
                name += f" horizon {r['horizon_p'] * 0.5:g} s"
            key = ("controller", r["n"], r["q"], r["scalar"]) if r.get("horizon_p", 20) == 20 else None
        elif r["kind"] == "keepout":
            name = (f"Controller<{r['n']},3,{r['scalar']},{r['n'] + 1}> keep-out "
                    f"(rows <= {r['max_keepout_rows']})")
            key = None
        else:
            name = f"DiscreteMpc<{r['p']},{r['q']},{r['scalar']}>"
            key = None
        t = TARGETS.get(key, {})
        tgt = []
        if "warm_mean" in t:
            tgt.append(f"mean <= {t['warm_mean']:,} ({'ok' if r['warm_mean_instructions'] <= t['warm_mean'] else 'MISSED'})")
        if "warm_worst" in t:
            tgt.append(f"worst <= {t['warm_worst']:,} ({'ok' if r['warm_worst_instructions'] <= t['warm_worst'] else 'MISSED'})")
        if "static_ram" in t:
            tgt.append(f"RAM <= {t['static_ram']:,} ({'ok' if r.get('static_ram_bytes', 1e9) <= t['static_ram'] else 'MISSED'})")
        if r["kind"] in ("discrete", "osqp", "tinympc"):
            ram = r.get("ram_total_bytes")
            tgt.append("fits 512 KB" if ram is not None and ram <= TEENSY_RAM else "does NOT fit 512 KB")
        if max(r["warm_worst_instructions"], r["cold_worst_instructions"]) > 0.9 * (1 << 24) * r["instructions_per_tick"]:
            tgt.append("WARNING: a step near the 24-bit SysTick wrap, worst figures unreliable")
        bad = "" if r["exit"] == 0 and (r.get("not_optimal_warm", 1) == 0 or r["kind"] in ("osqp", "tinympc")) else f" (exit {r['exit']}, not optimal {r.get('not_optimal_warm')})"
        print(f"| {name}{bad} | {fmt(r['warm_mean_instructions'])} | {fmt(r['warm_median_instructions'])} | "
              f"{fmt(r['warm_worst_instructions'])} | {fmt(r['cold_worst_instructions'])} | "
              f"{r['warm_mean_iterations']:.2f} | {fmt(r.get('static_ram_bytes'))} | "
              f"{fmt(r.get('stack_step_net_bytes'))} | {fmt(r['stack_configure_bytes'])} | {'; '.join(tgt)} |")
    for r in results:
        if r["kind"] == "failed":
            print(f"| {r['image']} FAILED (exit {r['exit']}): {' / '.join(r.get('error', []))} |")
    ratios = sorted({r["instructions_per_tick"] for r in results if "instructions_per_tick" in r})
    print(f"\nSysTick: {', '.join(f'{x:g}' for x in ratios)} instructions per tick (measured in every image "
          "on a 2-instruction loop); resolution one tick.")


def plots(results, outdir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 4, figsize=(20, 4.5))
    for scalar, ls in (("double", "-"), ("float", "--")):
        ctl = [r for r in results if r["kind"] == "controller" and r["scalar"] == scalar
               and r.get("horizon_p", 20) == 20]
        for n in sorted({r["n"] for r in ctl}):
            rs = sorted((r for r in ctl if r["n"] == n), key=lambda r: r["q"])
            if len(rs) < 2:
                continue
            q = [r["q"] for r in rs]
            ax[0].plot(q, [r["warm_mean_instructions"] for r in rs], ls, marker="o", label=f"n={n} {scalar}")
            ax[1].plot(q, [r.get("static_ram_bytes", 0) / 1024 for r in rs], ls, marker="o", label=f"n={n} {scalar}")
    ax[0].set(xlabel="axes q", ylabel="guest instructions per warm step (mean)", yscale="log",
              title="Controller<n,q>: instructions (not cycles)")
    ax[1].set(xlabel="axes q", ylabel="static RAM [KiB]", title="Controller<n,q>: static RAM")
    for q in sorted({r["q"] for r in results if r["kind"] == "discrete"}):
        for scalar in ("double", "float"):
            rs = sorted((r for r in results if r["kind"] == "discrete" and r["q"] == q and r["scalar"] == scalar),
                        key=lambda r: r["p"])
            if rs:
                ax[2].plot([r["p"] for r in rs], [r.get("ram_total_bytes", 0) / 1024 for r in rs], marker="s",
                           label=f"DiscreteMpc q={q} {scalar}")
        c = [r for r in results if r["kind"] == "controller" and r["q"] == q and r["scalar"] == "double"
             and r.get("horizon_p", 20) == 20]
        for r in c:
            if r["n"] in (3, 8):
                ax[2].axhline(r.get("ram_total_bytes", 0) / 1024, ls=":", label=f"Controller<{r['n']},{q}> (any horizon)")
    for kind, label, mk in (("osqp", "OSQP generated C", "^"), ("tinympc", "TinyMPC generated C++", "v")):
        rs = sorted((r for r in results if r["kind"] == kind), key=lambda r: r["p"])
        if rs:
            ax[2].plot([r["p"] for r in rs], [r.get("ram_total_bytes", 0) / 1024 for r in rs], marker=mk,
                       ls="--", label=f"{label} q=3")
            timed = [r for r in rs if r.get("steps", 400) >= 10]  # not the RAM-only images
            ax[3].plot([r["p"] for r in timed], [r["warm_mean_instructions"] for r in timed], marker=mk, ls="--",
                       label=f"{label} q=3")
    for q in (3, 6):
        rs = sorted((r for r in results if r["kind"] == "discrete" and r["q"] == q and r["scalar"] == "double"),
                    key=lambda r: r["p"])
        if rs:
            ax[3].plot([r["p"] for r in rs], [r["warm_mean_instructions"] for r in rs], marker="s",
                       label=f"DiscreteMpc q={q}")
    cs = sorted((r for r in results if r["kind"] == "controller" and r["n"] == 3 and r["q"] == 3
                 and r["scalar"] == "double"), key=horizon_of)
    if cs:
        ax[3].plot([horizon_of(r) for r in cs], [r["warm_mean_instructions"] for r in cs], marker="o",
                   label="Controller<3,3> (horizon = N periods)")
    ax[3].set(xlabel="horizon N (control periods)", ylabel="guest instructions per warm step (mean)",
              yscale="log", xscale="log", title="instructions against the horizon (not cycles)")
    ax[2].axhline(512, color="k", lw=1, label="Teensy 4.1 512 KB")
    ax[2].set(xlabel="samples P over the horizon", ylabel="RAM: static + stack + heap [KiB]", yscale="log",
              title="RAM against horizon samples")
    for a in ax:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=6)
    fig.tight_layout()
    path = os.path.join(outdir, "m7_bench.png")
    fig.savefig(path, dpi=120)
    print(f"plot: {path}")


def main():
    images = [l.strip() for l in open(sys.argv[1]) if l.strip()]
    results = load(images, sys.argv[2])
    with open(sys.argv[3], "w") as f:
        json.dump(results, f, indent=1)
    table(results)
    peers_table(results)
    if "--peers" in sys.argv:
        man = json.load(open(sys.argv[sys.argv.index("--peers") + 1]))
        v = man.get("versions", {})
        print(f"\nPeers generated at benchmark time from PyPI: OSQP {v.get('osqp')} (codegen, "
              f"parameters='matrices'), TinyMPC {v.get('tinympc')} (codegen sources, its per-solve print "
              f"removed); built with the same arm-none-eabi GCC and flags for the same QEMU board.")
        for k, why in man.get("missing", {}).items():
            print(f"MISSING peer {k}: {why}")
    print(f"results: {sys.argv[3]}")
    if "--plots" in sys.argv[4:]:
        plots(results, os.path.dirname(os.path.abspath(sys.argv[3])))


if __name__ == "__main__":
    main()
