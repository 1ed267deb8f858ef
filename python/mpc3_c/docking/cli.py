"""``python -m mpc3_c.docking``: the paper's docking study from the command line.

    python -m mpc3_c.docking                       one run of the paper's scenario, plots in out/docking
    python -m mpc3_c.docking --runs 500            the 500-run Monte Carlo campaign (process pool)
    python -m mpc3_c.docking --agents 2            two chasers, two faces
    python -m mpc3_c.docking --scenario behind_face
    python -m mpc3_c.docking --runs 20 --dask local

Run i of a campaign is seeded from (seed, i): ``--seed S --runs N`` always gives the same N runs.
Writes ``summary.json`` (the campaign), ``runs/run_NNNN.json`` (each run) and the PNG plots.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from typing import List, Optional

from .campaign import default_workers, executor, run_campaign
from .metrics import campaign_summary
from .scenario import BUNDLED, Scenario, ScenarioError
from .simulation import RunOptions


def _positive_int(name: str, minimum: int = 1):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{name} must be >= {minimum}, got {value}")
        return value

    return parse


def _dask_address(text: str) -> str:
    """'local' or a scheduler address that dask can parse (host:port, tcp://host:port, ...)."""
    if text == "local":
        return text
    try:
        from distributed.comm.addressing import parse_address, parse_host_port

        parse_host_port(parse_address(text)[1])
    except ImportError:
        raise argparse.ArgumentTypeError("--dask needs dask.distributed: pip install 'dask[distributed]'") from None
    except ValueError as exc:
        raise argparse.ArgumentTypeError(
            f"--dask must be 'local' or a scheduler address such as tcp://host:8786 ({exc})") from None
    return text


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m mpc3_c.docking", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", metavar="FILE",
                   help=f"a TOML/JSON scenario file or a bundled name ({', '.join(BUNDLED)}); "
                        "default: paper (two_chasers with --agents 2)")
    p.add_argument("--runs", type=_positive_int("--runs"), default=1, metavar="N",
                   help="Monte Carlo runs (default 1)")
    p.add_argument("--seed", type=_positive_int("--seed", 0), default=0, metavar="S",
                   help="campaign seed; run i uses SeedSequence([S, i]) (default 0)")
    p.add_argument("--agents", type=int, choices=(1, 2), help="chasers (default: the scenario's)")
    p.add_argument("--no-keepout", action="store_true",
                   help="fly without keep-out: no keep-out rows, routing round the small sphere only "
                        "(it collides)")
    p.add_argument("--through-contact", action="store_true",
                   help="after a contact, let the bodies pass through each other to measure how deep "
                        "the overlap goes (the run still counts as a collision)")
    p.add_argument("--out", default=os.path.join("out", "docking"), metavar="DIR",
                   help="output directory (default out/docking)")
    p.add_argument("--workers", type=_positive_int("--workers"), default=default_workers(), metavar="K",
                   help=f"worker processes (default {default_workers()})")
    p.add_argument("--dask", metavar="ADDRESS", type=_dask_address,
                   help="run on a dask.distributed cluster: 'local' starts a LocalCluster of K workers")
    p.add_argument("--no-plots", action="store_true", help="write the JSON only")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def _scenario(args: argparse.Namespace, p: argparse.ArgumentParser) -> Scenario:
    name = args.scenario or ("two_chasers" if args.agents == 2 else "paper")
    try:
        scenario = Scenario.load(name)
    except ScenarioError as exc:
        p.error(f"--scenario: {exc}")
    if args.agents is not None and args.agents != len(scenario.agents):
        if args.agents == 1:
            scenario = scenario.replace(agents=scenario.agents[:1])
        else:
            p.error(f"--agents 2: scenario {scenario.name!r} defines {len(scenario.agents)} chaser; "
                    "give a file with two [[agents]] tables (e.g. --scenario two_chasers)")
    return scenario


def main(argv: Optional[List[str]] = None) -> int:
    p = parser()
    args = p.parse_args(argv)
    scenario = _scenario(args, p)
    options = RunOptions(keepout=not args.no_keepout, stop_at_contact=not args.through_contact)
    runs_dir = os.path.join(args.out, "runs")
    os.makedirs(runs_dir, exist_ok=True)
    for name in os.listdir(runs_dir):  # a previous, larger campaign's runs would mislead
        if name.startswith("run_") and name.endswith(".json"):
            os.remove(os.path.join(runs_dir, name))
    start = time.perf_counter()
    try:
        with executor(args.workers, args.dask) as (pool, where):
            results = run_campaign(scenario, args.runs, args.seed, options, pool, progress=not args.quiet)
    except OSError as exc:
        if args.dask is None:
            raise
        print(f"error: --dask {args.dask}: {exc}", file=sys.stderr)  # e.g. no scheduler there
        return 2
    wall = time.perf_counter() - start
    summaries = [r.summary for r in results]
    for s in summaries:
        with open(os.path.join(runs_dir, f"run_{s['index']:04d}.json"), "w") as f:
            json.dump(s, f, indent=1)
    figures = campaign_summary(summaries)
    campaign = {
        "scenario": scenario.to_dict(),
        "seed": args.seed,
        "keepout": options.keepout,
        "stop_at_contact": options.stop_at_contact,
        "executor": where,
        "wall_time_s": wall,
        "summary": figures,
        "runs": [{"index": s["index"], "outcome": s["outcome"], "reason": s["reason"],
                  "min_s": s["min_s"], "t_end": s["t_end"]} for s in summaries],
    }
    plots: List[str] = []
    if not args.no_plots:
        from .plots import all_plots

        plots = all_plots(results, scenario, args.out)
    campaign["plots"] = plots
    with open(os.path.join(args.out, "summary.json"), "w") as f:
        json.dump(campaign, f, indent=1)
    print(table(scenario, campaign, args.out))
    return 0


def table(scenario: Scenario, campaign: dict, out: str) -> str:
    """The one-screen summary."""
    s = campaign["summary"]
    lines = [
        f"mpc3 docking: scenario {scenario.name!r}, {len(scenario.agents)} chaser(s), "
        f"keep-out {'on' if campaign['keepout'] else 'OFF'}, seed {campaign['seed']}",
        f"  {s['runs']} run(s) on {campaign['executor']} in {campaign['wall_time_s']:.1f} s wall",
        f"  docked            {s['docked']}/{s['runs']} ({100 * s['success_rate']:.1f} %)   outcomes: "
        + ", ".join(f"{k} {v}" for k, v in sorted(s["outcomes"].items())),
        f"  runs with s < 1   {s['runs_with_s_below_1']}",
    ]
    for label, key in (("min s", "min_s"), ("  under keep-out", "min_s_keepout_phase")):
        for pair, st in s[key].items():
            if st["count"]:
                lines.append(f"  {label:<15} {pair:<15} min {st['min']:.3f}  p1 {st['p01']:.3f}  "
                             f"median {st['median']:.3f}  max {st['max']:.3f}")
    t = s["time_to_dock"]
    if t["count"]:
        lines.append(f"  time to dock      mean {t['mean']:.1f} s  min {t['min']:.1f} s  max {t['max']:.1f} s")
    cap = s["capture"]
    if cap["gap"] is not None:
        lines.append(f"  worst at capture  gap {1e3 * cap['gap']:.1f} mm  lateral {1e3 * cap['lateral']:.1f} mm  "
                     f"speed {1e3 * cap['speed']:.2f} mm/s  attitude {cap['attitude_deg']:.2f} deg")
    lines += [
        f"  worst excess      velocity {1e3 * s['worst_velocity_excess']:.2f} mm/s over "
        f"{1e3 * scenario.limits.velocity:g}; force commanded {1e3 * s['worst_force_command_excess']:.2f} mN, "
        f"delivered {1e3 * s['worst_force_delivered_excess']:.2f} mN over {1e3 * scenario.limits.force:g}",
        f"  delta v           mean {1e3 * s['delta_v']['mean']:.1f} mm/s  max {1e3 * s['delta_v']['max']:.1f} mm/s",
        f"  solver            iterations mean {s['iterations_mean']:.2f} max {s['iterations_max']}; "
        f"step mean {s['step_us_mean']:.0f} us max {s['step_us_max']:.0f} us; failures {s['solver_failures']}",
        f"  guidance          mode switches per chaser {s['mode_switches_mean']:.1f}, docking aborts {s['aborts']}",
        f"  output            {os.path.join(out, 'summary.json')}, runs/, " + ", ".join(
            os.path.basename(x) for x in campaign["plots"]),
    ]
    return "\n".join(lines)
