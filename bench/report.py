#!/usr/bin/env python3
"""Tables and plots of the host benchmark (bench/run.sh): reads RESULTS/results_native.json
(bench_host), RESULTS/results_py.json (host_py.py) and RESULTS/osqp_sizes.txt, prints the summary
(the tables of docs/benchmarks.md, in Markdown), writes RESULTS/summary.json and the plots
RESULTS/host_native.png, RESULTS/host_python.png in the paper's Fig. 4 layout (time and memory
against q at p = 5, against p at q = 3 and q = 6).

    report.py host RESULTS [--peers manifest.json]

Ratios are peer / mpc3 of the same run, point by point (this machine is shared and noisy)."""

from __future__ import annotations

import argparse
import json
import os
import re

REF = "mpc3 Controller<3,{q}>"


def load(path):
    if not os.path.isfile(path):
        return None
    with open(path) as f:
        return json.load(f)


def osqp_sizes(path):
    out = {}
    if os.path.isfile(path):
        for line in open(path):
            f = line.split()
            if len(f) >= 3:
                out[f[0]] = int(f[1]) + int(f[2])  # .data + .bss
    return out


def native_points(nat, sizes):
    """{(q, p): {name: figures}} with OSQP's memory filled in from the workspace sizes."""
    pts = {}
    for pt in nat["points"]:
        d = {}
        for c in pt["contenders"]:
            if c["name"].startswith("OSQP"):
                key = c["memory_kind"].split("static: ")[-1]
                c["memory_bytes"] = sizes.get(key, -1)
                c["memory_kind"] = "static data of its generated workspace (.data + .bss)"
            d[c["name"]] = c
        pts[(pt["q"], pt["p"])] = {"contenders": d, "missing": pt.get("missing", [])}
    return pts


def python_points(py):
    pts = {}
    for pt in py["points"]:
        d = {k: v for k, v in pt["contenders"].items() if "median_ns" in v or "stopped" in v}
        for k, v in d.items():
            v.setdefault("memory_bytes", v.get("heap_setup_bytes", -1))
        pts[(pt["q"], pt["p"])] = {"contenders": d, "missing": []}
    return pts


def fmt_ns(x):
    if x is None:
        return "-"
    if x >= 1e6:
        return f"{x / 1e6:,.2f} ms"
    if x >= 1e3:
        return f"{x / 1e3:,.1f} µs"
    return f"{x:,.0f} ns"


def fmt_b(x):
    if x is None or x < 0:
        return "-"
    if x >= 1 << 20:
        return f"{x / (1 << 20):,.1f} MiB"
    if x >= 1 << 10:
        return f"{x / 1024:,.1f} KiB"
    return f"{x:,} B"


def worst_at(c):
    return f" (step {c['worst_step']}, {c['worst_step_iters']} it.)" if c.get("worst_step", -1) >= 0 else ""


def warm_worst(c):
    """The worst step after step 0 (each repetition's cold first solve), where the run has it."""
    if c.get("warm_worst_step", -1) < 1:
        return "-"
    return f"{fmt_ns(c['warm_worst_ns'])} (step {c['warm_worst_step']}, {c['warm_worst_step_iters']} it.)"


def headline(pts, q, p, title, out):
    """Every contender at (q, p) against mpc3 Controller<3,q> (and ICC peers against their n)."""
    if (q, p) not in pts:
        return
    cs = pts[(q, p)]["contenders"]
    ref = cs.get(REF.format(q=q))
    lines = [f"\n### {title}: q = {q}, p = {p} (horizon {p * 0.5:g} s)\n",
             "| contender | QP | median | p99 | worst | worst after step 0 | median / mpc3 | worst / mpc3 | "
             "iterations mean/max | memory | memory / mpc3 | closed-loop cost | cost vs mpc3 | u excess | v excess | "
             "failed steps |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    rows = []
    for name, c in cs.items():
        if "median_ns" not in c:
            lines.append(f"| {name} | {c.get('qp', '')} | {c.get('stopped') or 'no figures'} |" + " |" * 13)
            continue
        r = ref
        if name.startswith(("DAQP on", "quadprog on", "OSQP on")):  # against mpc3 of the same n
            n = name.split("<")[1].split(",")[0]
            r = cs.get(f"mpc3 Controller<{n},{q}>", ref)
        ratio = c["median_ns"] / r["median_ns"] if r else None
        wratio = c["worst_ns"] / r["worst_ns"] if r else None
        mem = c.get("memory_bytes", -1)
        mratio = mem / r["memory_bytes"] if r and mem and mem > 0 and r.get("memory_bytes", 0) > 0 else None
        dcost = (c["cost"] / r["cost"] - 1) * 100 if r and "cost" in c else None
        rows.append(dict(name=name, ratio=ratio, wratio=wratio, mratio=mratio, dcost=dcost, median=c["median_ns"]))
        lines.append(
            f"| {name} | {c.get('qp', '')} | {fmt_ns(c['median_ns'])} | {fmt_ns(c['p99_ns'])} | "
            f"{fmt_ns(c['worst_ns'])}{worst_at(c)} | {warm_worst(c)} | {ratio:,.1f}× | {wratio:,.1f}× | {c['iter_mean']:.2f} / {c['iter_max']} | "
            f"{fmt_b(mem)} | {'-' if mratio is None else f'{mratio:,.1f}×'} | {c['cost']:.4f} | "
            f"{'-' if dcost is None else f'{dcost:+.2f} %'} | {c['u_excess']:.1e} | {c['v_excess']:.1e} | "
            f"{c['failures']} |")
    for m in pts[(q, p)]["missing"]:
        lines.append(f"| MISSING: {m} |" + " |" * 15)
    out.append("\n".join(lines))
    return rows


def flatness(pts, qs, names, title, out):
    """Time and memory against p for the given contenders; p200/p5 ratios."""
    lines = [f"\n### {title}\n", "| q | contender | " + " | ".join(
        f"p = {p}" for p in (5, 20, 100, 200)) + " | time p200/p5 | memory p200/p5 |",
             "|---|---|" + "---:|" * 6]
    for q in qs:
        for nm in names:
            name = nm.format(q=q)
            row = [pts.get((q, p), {}).get("contenders", {}).get(name) for p in (5, 20, 100, 200)]
            if not any(row):
                continue
            cells = [f"{fmt_ns(c['median_ns'])}, {fmt_b(c.get('memory_bytes'))}" if c and "median_ns" in c else "-"
                     for c in row]
            tr = row[3]["median_ns"] / row[0]["median_ns"] if row[0] and row[3] and "median_ns" in row[3] else None
            mr = (row[3]["memory_bytes"] / row[0]["memory_bytes"]
                  if row[0] and row[3] and row[0].get("memory_bytes", 0) > 0 and row[3].get("memory_bytes", 0) > 0
                  else None)
            lines.append(f"| {q} | {name} | " + " | ".join(cells) + f" | {'-' if tr is None else f'{tr:.2f}'} | "
                         f"{'-' if mr is None else f'{mr:.2f}'} |")
    out.append("\n".join(lines))


def ratios_vs_p(pts, q, title, out):
    """Each discrete MPC's median over mpc3 Controller<3,q>'s at p = 5, 20, 100, 200."""
    names = ["mpc3 DiscreteMpc", "DAQP condensed", "OSQP sparse (codegen)", "OSQP sparse", "quadprog condensed",
             "TinyMPC", "TinyMPC (codegen)"]
    lines = [f"\n### {title}: q = {q}, discrete MPC time / mpc3 Controller<3,{q}> time (same run)\n",
             "| contender | p = 5 | p = 20 | p = 100 | p = 200 |", "|---|---:|---:|---:|---:|"]
    for name in names:
        cells, any_ = [], False
        for p in (5, 20, 100, 200):
            cs = pts.get((q, p), {}).get("contenders", {})
            c, r = cs.get(name), cs.get(REF.format(q=q))
            if c and r and "median_ns" in c:
                cells.append(f"{c['median_ns'] / r['median_ns']:,.1f}×")
                any_ = True
            else:
                cells.append("-")
        if any_:
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
    out.append("\n".join(lines))


PLOTTED = ["mpc3 Controller<3,q>", "mpc3 Controller<8,q>", "mpc3 DiscreteMpc", "DAQP condensed",
           "quadprog condensed", "OSQP sparse", "OSQP sparse (codegen)", "TinyMPC", "TinyMPC (codegen)",
           "DAQP on mpc3 QP <3,q>", "quadprog on mpc3 QP <3,q>", "OSQP on mpc3 QP <3,q>",
           "OSQP on mpc3 QP <3,q> (codegen)"]


def generic(name):
    return re.sub(r"<(\d+),\d+>", r"<\1,q>", name)


def plot(pts, path, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 4, figsize=(20, 5.6))
    style = {n: dict(marker="os^vD<>ph*Xd+"[i % 13], ls="-" if n.startswith("mpc3 Controller") else "--",
                     lw=2.2 if n.startswith("mpc3 Controller") else 1.2)
             for i, n in enumerate(PLOTTED)}

    def series(sel, key, xkey):
        out = {}
        for (q, p), v in sorted(pts.items()):
            if not sel(q, p):
                continue
            for n, c in v["contenders"].items():
                g = generic(n)
                val = c.get(key)
                if g not in style or val is None or (key == "memory_bytes" and val <= 0) or "median_ns" not in c:
                    continue
                out.setdefault(g, []).append((q if xkey == "q" else p, val))
        return out

    panels = [(lambda q, p: p == 5, "median_ns", "q", "time per step [s]", "against q, p = 5"),
              (lambda q, p: p == 5, "memory_bytes", "q", "memory [B]", "against q, p = 5"),
              (lambda q, p: q == 6, "median_ns", "p", "time per step [s]", "against the horizon, q = 6"),
              (lambda q, p: q == 6, "memory_bytes", "p", "memory [B]", "against the horizon, q = 6")]
    handles = {}
    for a, (sel, key, xkey, lab, ttl) in zip(ax, panels):
        for n, xy in series(sel, key, xkey).items():
            xy.sort()
            line, = a.plot([x for x, _ in xy], [y * (1e-9 if key == "median_ns" else 1) for _, y in xy],
                           label=n, **style[n])
            handles.setdefault(n, line)
        a.set(xlabel="axes q" if xkey == "q" else "horizon p (control periods of 0.5 s)", ylabel=lab,
              yscale="log", title=ttl)
        if xkey == "p":
            a.set_xscale("log")
        a.grid(True, which="both", alpha=0.3)
    names = [n for n in PLOTTED if n in handles]
    fig.legend([handles[n] for n in names], names, loc="lower center", ncol=5, fontsize=8)
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.14, 1, 0.95))
    fig.savefig(path, dpi=110)
    return path


def host(args):
    res = args.results
    nat = load(os.path.join(res, "results_native.json"))
    py = load(os.path.join(res, "results_py.json"))
    man = load(args.peers) if args.peers else None
    out = []
    summary = {}
    if man:
        v = man.get("versions", {})
        out.append(f"Peers (PyPI, fetched at benchmark time): DAQP {v.get('daqp')} (C sources from its sdist), "
                   f"OSQP {v.get('osqp')} (generated C, parameters='matrices'), TinyMPC {v.get('tinympc')} "
                   f"(generated C++); numpy {v.get('numpy')}, scipy {v.get('scipy')}.")
        for k, why in man.get("missing", {}).items():
            out.append(f"MISSING peer {k}: {why}")
    if nat:
        npts = native_points(nat, osqp_sizes(os.path.join(res, "osqp_sizes.txt")))
        out.append(f"\n## Native ({nat['machine']}, {nat['compiler']}, {nat['flags']}; {nat['steps']} steps, "
                   f"{nat['reps']} repetitions, per-step minimum over them)")
        summary["native_headline"] = headline(npts, 3, 20, "Native", out)
        ratios_vs_p(npts, 3, "Native", out)
        ratios_vs_p(npts, 6, "Native", out)
        flatness(npts, (3, 6), [REF, "mpc3 Controller<8,{q}>", "mpc3 DiscreteMpc", "DAQP condensed",
                                "OSQP sparse (codegen)"], "Native: time and memory against the horizon", out)
        qs = [q for q in range(1, 7) if (q, 5) in npts]
        lines = ["\n### Native: q = 1..6 at p = 5, median time / memory\n",
                 "| contender | " + " | ".join(f"q = {q}" for q in qs) + " |", "|---|" + "---:|" * len(qs)]
        names = sorted({n.replace(f",{q}>", ",q>") for q in qs for n in npts[(q, 5)]["contenders"]})
        for g in names:
            cells = []
            for q in qs:
                c = npts[(q, 5)]["contenders"].get(g.replace(",q>", f",{q}>"))
                cells.append(f"{fmt_ns(c['median_ns'])} / {fmt_b(c.get('memory_bytes'))}" if c else "-")
            lines.append(f"| {g} | " + " | ".join(cells) + " |")
        out.append("\n".join(lines))
        print("plot:", plot(npts, os.path.join(res, "host_native.png"),
                            "Host, native: time per step and memory (median; mpc3 solid, peers dashed)"))
    if py:
        ppts = python_points(py)
        out.append(f"\n## Python ({py['versions'].get('platform')}, Python {py['versions'].get('python')}; "
                   f"{py['steps']} steps, {py['reps']} repetitions; memory: heap allocated at set-up, mallinfo2)")
        summary["python_headline"] = headline(ppts, 3, 20, "Python", out)
        ratios_vs_p(ppts, 3, "Python", out)
        ratios_vs_p(ppts, 6, "Python", out)
        flatness(ppts, (3, 6), [REF, "mpc3 Controller<8,{q}>", "DAQP condensed", "OSQP sparse", "TinyMPC"],
                 "Python: time and set-up heap against the horizon", out)
        for k, why in py.get("missing", {}).items():
            out.append(f"MISSING (Python): {k}: {why}")
        print("plot:", plot(ppts, os.path.join(res, "host_python.png"),
                            "Host, Python: time per step and set-up heap (median; mpc3 solid, peers dashed)"))
    text = "\n".join(out) + "\n"
    print(text)
    with open(os.path.join(res, "summary.md"), "w") as f:
        f.write(text)
    with open(os.path.join(res, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
    print(f"summary: {os.path.join(res, 'summary.md')}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    h = sub.add_parser("host")
    h.add_argument("results")
    h.add_argument("--peers")
    a = ap.parse_args()
    if a.cmd == "host":
        host(a)


if __name__ == "__main__":
    main()
