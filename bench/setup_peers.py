#!/usr/bin/env python3
"""Brings the peers of the native and M7 benchmarks from PyPI at benchmark time, into a build
directory (never into the repository):

  daqp      DAQP's C sources from its PyPI sdist (pip download --no-deps --no-binary daqp: daqp alone from source; with
            :all: pip would build numpy from source just to read the metadata, minutes here),
            csrc/src and csrc/include, the version installed in this Python
  osqp      OSQP's generated embedded C (osqp.OSQP.codegen, parameters='matrices', one prefix per
            problem, the solver sources once) for the sparse discrete MPC of task.py and, for the
            host, for mpc3's own ICC QP
  tinympc   TinyMPC's generated C++ (its codegen writes the sources, then tries to build a Python
            module, which needs pybind11 from the internet: that last step is not run here). The
            generated admm.cpp prints a line with std::cout after every solve: that line is
            removed (it would only add to TinyMPC's time and pull iostream into the M7 image).

    setup_peers.py OUT_DIR [--host q:p ...] [--icc n:q:p ...] [--tiny q:p ...] [--m7]

writes OUT_DIR/manifest.json (what was made, versions, what failed and why) and
OUT_DIR/peers.cmake (variables for bench/CMakeLists.txt and bench/m7/CMakeLists.txt). A peer that
cannot be had is recorded as missing with the reason; the benchmarks then report it."""

from __future__ import annotations

import argparse
import glob
import importlib.resources
import json
import os
import shutil
import subprocess
import sys
import tarfile
from importlib import metadata

import numpy as np
import scipy.sparse as sp

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import peers_py  # noqa: E402
import task  # noqa: E402


def daqp_sources(out, manifest):
    try:
        version = metadata.version("daqp")
    except metadata.PackageNotFoundError:
        version = None
    dest = os.path.join(out, "daqp")
    stamp = os.path.join(dest, "VERSION")
    if os.path.isfile(stamp) and version and open(stamp).read().strip() == version:
        manifest["daqp"] = {"dir": os.path.join(dest, "csrc"), "version": version}
        return
    shutil.rmtree(dest, ignore_errors=True)
    os.makedirs(dest)
    spec = f"daqp=={version}" if version else "daqp"
    r = subprocess.run([sys.executable, "-m", "pip", "download", "--no-deps", "--no-binary", "daqp",
                        "-d", dest, spec], capture_output=True, text=True)
    sdists = glob.glob(os.path.join(dest, "daqp-*.tar.gz"))
    if r.returncode != 0 or not sdists:
        manifest["missing"]["daqp"] = f"pip download {spec} failed: {r.stderr.strip()[-400:]}"
        return
    with tarfile.open(sdists[0]) as t:
        t.extractall(dest)
    top = [d for d in glob.glob(os.path.join(dest, "daqp-*")) if os.path.isdir(d)][0]
    csrc = os.path.join(top, "csrc")
    if not (os.path.isfile(os.path.join(csrc, "src", "daqp.c")) and
            os.path.isfile(os.path.join(csrc, "include", "api.h"))):
        manifest["missing"]["daqp"] = f"{os.path.basename(sdists[0])} has no csrc/src/daqp.c"
        return
    shutil.move(csrc, os.path.join(dest, "csrc"))
    with open(stamp, "w") as f:
        f.write((version or os.path.basename(sdists[0])) + "\n")
    manifest["daqp"] = {"dir": os.path.join(dest, "csrc"), "version": version,
                        "sdist": os.path.basename(sdists[0])}


# parameters='matrices' (OSQP's embedded mode 2): the generated solver can refactorise, so it
# adapts rho as OSQP does by default. With 'vectors' (mode 1, rho fixed) it needed 664 iterations
# a step on average and hit the 4,000 cap on 12 of 400 steps at q = 3, p = 20 (measured here).
OSQP_PARAMETERS = "matrices"


def osqp_problem(kind, q, p, n=None):
    """P (upper triangle), A, and zero-state data of the sparse discrete QP or of mpc3's ICC QP."""
    if kind == "sparse":
        qp = task.SparseQp(p, q)
        lo, hi = qp.bounds(np.zeros(q), np.zeros(q))
        return sp.triu(qp.P).tocsc(), qp.A.tocsc(), lo, hi, qp
    import mpc3_c
    icc = task.IccQp(mpc3_c.Controller(n, q, **task.mpc3_options(p * task.TS)))
    G = icc.one_sided()
    lo, hi = icc.bounds(np.zeros(q))
    return (sp.csc_matrix(np.triu(icc.H)), sp.csc_matrix(G), np.full(G.shape[0], -np.inf),
            np.r_[hi, -lo], icc)


def osqp_codegen(out, name, kind, q, p, n, manifest):
    import osqp
    folder = os.path.join(out, "osqp", name)
    P, A, lo, hi, _ = osqp_problem(kind, q, p, n)
    s = osqp.OSQP()
    s.setup(P, np.zeros(P.shape[0]), A, lo, hi, **peers_py.OSQP_SETTINGS)
    s.codegen(folder, parameters=OSQP_PARAMETERS, prefix=name + "_", force_rewrite=True, compile=False,
              include_codegen_src=True)
    manifest["osqp"].append({"name": name, "kind": kind, "q": q, "p": p, "n": n, "dir": folder,
                             "variables": int(P.shape[0]), "rows": int(A.shape[0]),
                             "nnz_P": int(P.nnz), "nnz_A": int(A.nnz)})


def tinympc_codegen(out, name, q, p, manifest):
    import tinympc
    folder = os.path.abspath(os.path.join(out, "tinympc", name))
    shutil.rmtree(folder, ignore_errors=True)
    os.makedirs(folder)
    c = peers_py.TinyMpc(p, q)  # the same set-up as the Python contender
    status = c.m._solver.codegen(folder + os.sep, False)  # writes src/tiny_data.cpp, tiny_main.cpp
    src = importlib.resources.files("tinympc.codegen").joinpath("codegen_src")
    with importlib.resources.as_file(src) as path:
        shutil.copytree(path, folder, dirs_exist_ok=True)
    admm = os.path.join(folder, "tinympc", "admm.cpp")
    text = open(admm).read()
    marker = 'std::cout << "Solver converged in "'
    lines = [ln for ln in text.splitlines(True) if marker not in ln]
    removed = len(text.splitlines()) - len(lines)
    open(admm, "w").write("".join(lines))
    manifest["tinympc"].append({"name": name, "q": q, "p": p, "N": p + 1, "dir": folder,
                                "codegen_status": int(status) if status is not None else None,
                                "print_lines_removed": removed, "rho": peers_py.RHO_TINY})


def parse(items, k):
    out = []
    for it in items or []:
        f = [int(x) for x in it.split(":")]
        if len(f) != k:
            raise SystemExit(f"bad size {it!r}")
        out.append(tuple(f))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("--host", nargs="*", default=[], help="q:p of OSQP sparse discrete workspaces")
    ap.add_argument("--icc", nargs="*", default=[], help="n:q:p of OSQP workspaces on mpc3's QP")
    ap.add_argument("--tiny", nargs="*", default=[], help="q:p of TinyMPC generated code")
    a = ap.parse_args()
    out = os.path.abspath(a.out)
    os.makedirs(out, exist_ok=True)
    manifest = {"missing": {}, "osqp": [], "tinympc": [], "versions": {}}
    for d in ("daqp", "osqp", "tinympc", "numpy", "scipy"):
        try:
            manifest["versions"][d] = metadata.version(d)
        except metadata.PackageNotFoundError:
            manifest["versions"][d] = None
    daqp_sources(out, manifest)
    shutil.rmtree(os.path.join(out, "osqp"), ignore_errors=True)
    shutil.rmtree(os.path.join(out, "tinympc"), ignore_errors=True)
    # Each problem on its own: one that cannot be generated is recorded, the others still are.
    jobs = [(f"osqp_sparse_q{q}_p{p}", "osqp", lambda q=q, p=p: osqp_codegen(
                out, f"osqp_sparse_q{q}_p{p}", "sparse", q, p, None, manifest)) for q, p in parse(a.host, 2)]
    jobs += [(f"osqp_icc_n{n}_q{q}_p{p}", "osqp", lambda n=n, q=q, p=p: osqp_codegen(
                out, f"osqp_icc_n{n}_q{q}_p{p}", "icc", q, p, n, manifest)) for n, q, p in parse(a.icc, 3)]
    jobs += [(f"tiny_q{q}_p{p}", "tinympc", lambda q=q, p=p: tinympc_codegen(
                out, f"tiny_q{q}_p{p}", q, p, manifest)) for q, p in parse(a.tiny, 2)]
    for name, peer, job in jobs:
        try:
            job()
        except Exception as e:  # the peer's package missing, or mpc3_c without this size
            manifest["missing"][name] = f"{peer}: {type(e).__name__}: {e}"
    with open(os.path.join(out, "manifest.json"), "w") as f:
        json.dump(manifest, f, indent=1)
    # CMake view: the DAQP directory, and one list entry per generated problem.
    lines = [f'set(BENCH_DAQP_DIR "{manifest.get("daqp", {}).get("dir", "")}")',
             f'set(BENCH_DAQP_VERSION "{manifest["versions"].get("daqp") or ""}")',
             f'set(BENCH_OSQP_VERSION "{manifest["versions"].get("osqp") or ""}")',
             f'set(BENCH_TINYMPC_VERSION "{manifest["versions"].get("tinympc") or ""}")']
    osqp_entries = [f'{e["name"]}|{e["kind"]}|{e["q"]}|{e["p"]}|{e["n"] or 0}|{e["dir"]}'
                    for e in manifest["osqp"]]
    tiny_entries = [f'{e["name"]}|{e["q"]}|{e["p"]}|{e["dir"]}' for e in manifest["tinympc"]]
    lines.append('set(BENCH_OSQP_PROBLEMS "' + ";".join(osqp_entries) + '")')
    lines.append('set(BENCH_TINYMPC_PROBLEMS "' + ";".join(tiny_entries) + '")')
    with open(os.path.join(out, "peers.cmake"), "w") as f:
        f.write("# written by bench/setup_peers.py\n" + "\n".join(lines) + "\n")
    for k, why in manifest["missing"].items():
        print(f"setup_peers: MISSING {k}: {why}")
    print(f"setup_peers: DAQP {manifest.get('daqp', {}).get('version')}, {len(manifest['osqp'])} OSQP "
          f"problems, {len(manifest['tinympc'])} TinyMPC problems in {out}")


if __name__ == "__main__":
    main()
