#!/usr/bin/env python3
"""The Python benchmark: mpc3 through its Python package against the peers' Python packages, on
the task of task.py, all contenders interleaved step by step in this one process.

    host_py.py [--quick] [--full] [--points q:p,...] [--reps R] [--out results_py.json]

For every sweep point (q, p) it builds the contenders (peers_py.py), then runs the closed loop
REPS times: each contender drives its own copy of the plant from the same initial state with the
same targets and the same disturbance sequence; the contenders take turns in an
order that rotates from repetition to repetition (each contender runs its whole loop in turn), and
each step() is timed with perf_counter_ns. Figures
per contender: per-step time (median, p99, worst of the per-step minimum over the repetitions,
which filters preemption of this shared machine), iterations, the heap it allocated at set-up
(glibc mallinfo2, arenas and mmaps), closed-loop cost, worst limit excess, failures.

Peers that cannot be imported are reported as missing, never silently left out."""

from __future__ import annotations

import argparse
import ctypes
import gc
import json
import os
import platform
import sys
import time
from importlib import metadata

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import peers_py as P  # noqa: E402
import task  # noqa: E402

BUDGET_S = 60.0  # wall time one contender may spend at one sweep point (all repetitions)


# ---- heap accounting -----------------------------------------------------------------------------
class _Mallinfo2(ctypes.Structure):
    _fields_ = [(n, ctypes.c_size_t) for n in
                ("arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks", "fsmblks", "uordblks",
                 "fordblks", "keepcost")]


try:
    _libc = ctypes.CDLL("libc.so.6")
    _libc.mallinfo2.restype = _Mallinfo2
except (OSError, AttributeError):  # not glibc
    _libc = None


def heap_in_use():
    if _libc is None:
        return 0
    m = _libc.mallinfo2()
    return int(m.uordblks + m.hblkhd)


# ---- the contenders of one sweep point -------------------------------------------------------------
def build(q, p, ns, report_missing):
    """(name -> constructor) for point (q, p); missing peers are recorded in report_missing."""
    horizon = p * task.TS
    makers = []
    try:
        import mpc3_c
        sizes = set(mpc3_c.supported_sizes())
    except Exception:
        sizes = set()
    for n in ns:
        if sizes and (n, q) not in sizes:
            report_missing[f"mpc3 Controller<{n},{q}> and the peers on its QP"] = \
                "not among the C API's compiled sizes"
    ns = [n for n in ns if (n, q) in sizes or not sizes]
    for n in ns:
        makers.append(("mpc3", lambda n=n: P.Mpc3Controller(n, q, horizon)))

    def discrete():
        if P.Mpc3Discrete.available(p, q):
            return P.Mpc3Discrete(p, q)
        report_missing[f"mpc3 DiscreteMpc p={p} q={q}"] = "not among the C API's compiled sizes"
        return None

    makers.append(("mpc3", discrete))
    makers.append(("osqp", lambda: P.OsqpSparse(p, q)))
    makers.append(("daqp", lambda: P.DaqpDense(task.CondensedQp(p, q), "discrete", "DAQP condensed")))
    makers.append(("quadprog", lambda: P.QuadprogDense(task.CondensedQp(p, q), "discrete", "quadprog condensed")))
    makers.append(("tinympc", lambda: P.TinyMpc(p, q)))

    def icc(cls, n, label):
        import mpc3_c
        qp = task.IccQp(mpc3_c.Controller(n, q, **task.mpc3_options(horizon)))
        return cls(qp, "icc", f"{label} on mpc3 QP <{n},{q}>")

    for n in ns:
        makers.append(("daqp", lambda n=n: icc(P.DaqpDense, n, "DAQP")))
        makers.append(("quadprog", lambda n=n: icc(P.QuadprogDense, n, "quadprog")))
        makers.append(("osqp", lambda n=n: icc(P.OsqpDense, n, "OSQP")))
    out = []
    for module, make in makers:
        try:
            __import__(module if module != "mpc3" else "mpc3_c")
        except ImportError as e:
            report_missing.setdefault(module, str(e))
            continue
        out.append(make)
    return out


def run_point(q, p, ns, steps, reps, missing):
    scen = task.Scenario(q, steps)
    makers = build(q, p, ns, missing)
    results = {}
    order_names = []
    for rep in range(reps):
        cs, heap = [], []
        for make in makers:
            gc.collect()
            h0 = heap_in_use()
            try:
                c = make()
            except Exception as e:  # a peer that fails to set up is reported
                c = None
                err = f"{type(e).__name__}: {e}"
                results.setdefault(f"setup failure {len(results)}", {"error": err})
            h1 = heap_in_use()
            if c is None:
                continue
            cs.append(c)
            heap.append(h1 - h0)
        if rep == 0:
            order_names = [c.name for c in cs]
            for c, hb in zip(cs, heap):
                results[c.name] = {"family": c.family, "qp": c.qp_size, "heap_setup_bytes": hb,
                                   "ns": None, "stopped": None}
        xs = {c.name: np.zeros((steps + 1, q)) for c in cs}
        vs = {c.name: np.zeros((steps + 1, q)) for c in cs}
        us = {c.name: np.zeros((steps, q)) for c in cs}
        ns_ = {c.name: np.full(steps, np.nan) for c in cs}
        it = {c.name: np.zeros(steps, dtype=int) for c in cs}
        fails = {c.name: 0 for c in cs}
        spent = {c.name: 0.0 for c in cs}
        clock = time.perf_counter_ns
        # Contender by contender, each its whole closed loop, the order rotating from repetition
        # to repetition (as bench_host does: interleaving single steps would run each step of a
        # small controller with the caches emptied by the large peers in between).
        for j in range(len(cs)):
            c = cs[(j + rep) % len(cs)]
            if results[c.name]["stopped"]:
                continue
            X, V, U, T, I = xs[c.name], vs[c.name], us[c.name], ns_[c.name], it[c.name]
            X[0], V[0] = scen.x0, scen.v0
            for k in range(steps):
                x, v = X[k], V[k]
                t0 = clock()
                u, iters, ok = c.step(x, v, scen.targets[k])
                t1 = clock()
                u = np.asarray(u, dtype=float)
                if not ok or not np.all(np.isfinite(u)):
                    fails[c.name] += 1
                    if not np.all(np.isfinite(u)):
                        u = np.zeros(q)
                T[k], I[k], U[k] = t1 - t0, iters, u
                spent[c.name] += (t1 - t0) * 1e-9
                X[k + 1], V[k + 1] = scen.plant(x, v, u, scen.noise[k])
                if spent[c.name] * reps > BUDGET_S and k < steps - 1:
                    results[c.name]["stopped"] = f"time budget: {k + 1} of {steps} steps in repetition {rep + 1}"
                    break
        for c in cs:
            r = results[c.name]
            if r["stopped"]:
                continue
            r["ns"] = ns_[c.name] if r["ns"] is None else np.fmin(r["ns"], ns_[c.name])
            if rep == 0:
                cost, ue, ve = task.closed_loop_metrics(xs[c.name], vs[c.name], us[c.name], scen.targets)
                r.update(cost=cost, u_excess=ue, v_excess=ve, failures=int(fails[c.name]),
                         iter_mean=float(np.mean(it[c.name])), iter_max=int(np.max(it[c.name])),
                         final_error=float(np.linalg.norm(xs[c.name][-1] - scen.targets[-1])),
                         step_iters=it[c.name].copy())
        del cs
    for name in order_names:
        r = results[name]
        if r.get("ns") is not None:
            per_step, step_iters = r.pop("ns"), r.pop("step_iters", None)
            v = np.sort(per_step)
            r.update(median_ns=float(np.median(v)), p99_ns=float(v[int(0.99 * (len(v) - 1))]),
                     worst_ns=float(v[-1]), mean_ns=float(np.mean(v)))
            if len(per_step) > 1:  # after step 0, each repetition's cold first solve
                k = int(np.argmax(per_step[1:])) + 1
                r.update(warm_worst_ns=float(per_step[k]), warm_worst_step=k,
                         warm_worst_step_iters=int(step_iters[k]) if step_iters is not None else 0)
        else:
            r.pop("ns", None)
            r.pop("step_iters", None)
    return results


def versions():
    out = {"python": sys.version.split()[0], "platform": platform.platform(),
           "cpu": platform.processor() or _cpu_model()}
    for d in ("numpy", "scipy", "osqp", "daqp", "quadprog", "tinympc", "cffi"):
        try:
            out[d] = metadata.version(d)
        except metadata.PackageNotFoundError:
            out[d] = None
    try:
        import mpc3_c
        out["mpc3_c"] = mpc3_c.__version__
        out["mpc3_library"] = str(mpc3_c.library_path())
    except Exception as e:
        out["mpc3_c"] = f"not importable: {e}"
    return out


def _cpu_model():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "?"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer points, steps and repetitions")
    ap.add_argument("--full", action="store_true", help="every p of the sweep (5, 10, 20, 40, 60, 100, 150, 200)")
    ap.add_argument("--out", default="results_py.json")
    ap.add_argument("--points", help="only these sweep points, q:p,q:p (e.g. 3:5,3:20)")
    ap.add_argument("--reps", type=int, help="repetitions (the per-step minimum is over them)")
    a = ap.parse_args()
    steps, reps = (200, 1) if a.quick else (task.STEPS, 3)
    reps = a.reps or reps
    ps = [5, 20, 100, 200] if not a.full else [5, 10, 20, 40, 60, 100, 150, 200]
    if a.quick:
        ps = [5, 20, 200]
    qs = [1, 2, 3, 4, 5, 6] if not a.quick else [1, 3, 6]
    points = [("q", q, 5) for q in qs] + [("p", 3, p) for p in ps] + [("p", 6, p) for p in ps]
    if a.points:
        points = [("p",) + tuple(int(x) for x in pt.split(":")) for pt in a.points.split(",")]
    seen, todo = set(), []
    for sweep, q, p in points:
        if (q, p) not in seen:
            seen.add((q, p))
            todo.append((q, p))
    missing = {}
    out = {"kind": "host_python", "steps": steps, "reps": reps, "ts": task.TS, "versions": versions(),
           "eps": P.EPS, "points": []}
    # TinyMPC's C++ prints a line per solve on fd 1: fd 1 goes to /dev/null while the points run,
    # this script's own lines go to the saved descriptor.
    sys.stdout.flush()
    console = os.fdopen(os.dup(1), "w", buffering=1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    try:
        for q, p in todo:
            t0 = time.time()
            res = run_point(q, p, (3, 8), steps, reps, missing)
            out["points"].append({"q": q, "p": p, "horizon": p * task.TS, "contenders": res})
            print(f"[py] q={q} p={p}: {len(res)} contenders, {time.time() - t0:.1f} s", file=console)
    finally:
        sys.stdout.flush()
        os.dup2(console.fileno(), 1)
    out["missing"] = missing
    for k, why in missing.items():
        print(f"[py] MISSING peer {k}: {why}")
    with open(a.out, "w") as f:
        json.dump(out, f, indent=1)
    print(f"[py] results: {a.out}")


if __name__ == "__main__":
    main()
