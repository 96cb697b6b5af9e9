"""``wovenflow homogenise OUT_DIR``: the six periodic load cases, the 6x6 stiffness and the constants."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from wovenflow.cli.display import stderr

__all__ = ["add_parser", "cmd_homogenise", "format_result"]

LABELS = ("11", "22", "33", "12", "13", "23")


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register the sub-command."""
    p = sub.add_parser("homogenise", help="solve the six periodic load cases of model_ccx_periodic.inp: 6x6 stiffness, constants")
    p.add_argument("out_dir", help="output folder of a run with analysis.boundary: periodic")
    p.add_argument("--json", action="store_true", help="print the result as JSON on stdout")
    p.add_argument("--solver", choices=("spooles", "iterative", "scaling"), default=None,
                   help="CalculiX solver: SPOOLES (direct), ITERATIVE CHOLESKY or ITERATIVE SCALING "
                        "(default: the deck's, SPOOLES up to 40,000 nodes)")
    p.add_argument("--processes", type=_positive, default=None,
                   help="ccx runs the six cases are split into (default 2 on 2 cores or more)")
    p.add_argument("--concurrent", type=_positive, default=None,
                   help="ccx runs at a time (default: all; 1 bounds the memory to one run's)")
    p.add_argument("--threads", type=_positive, default=None,
                   help="threads per ccx run (OMP_NUM_THREADS; default: the cores shared among the concurrent runs)")
    p.add_argument("--timeout", type=_positive, default=3600,
                   help="seconds the whole solve may take before ccx is stopped (default 3600)")


def _positive(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be 1 or more, not {value}")
    return value


def format_result(r: dict) -> str:
    """The 6x6 matrix, the engineering constants and the checks as plain text."""
    lines = ["effective stiffness C (MPa, Voigt 11 22 33 12 13 23, engineering shear)"]
    lines.append("      " + "".join(f"{v:>12}" for v in LABELS))
    lines += [f"{LABELS[i]:>6}" + "".join(f"{v:12.1f}" for v in row) for i, row in enumerate(r["stiffness"])]
    e = r["engineering"]
    lines.append("E1 {E1:.1f}  E2 {E2:.1f}  E3 {E3:.1f}  G12 {G12:.1f}  G13 {G13:.1f}  G23 {G23:.1f} MPa".format(**e))
    lines.append("nu12 {nu12:.4f}  nu13 {nu13:.4f}  nu23 {nu23:.4f}".format(**e))
    worst_energy = max(row["relative_error"] or 0.0 for row in r["energy_check"])
    lines.append(f"symmetry error {r['symmetry_error']:.2e}, positive definite {r['positive_definite']}, "
                 f"energy check max {worst_energy:.1e}, periodicity residual max {max(p['max'] for p in r['periodicity']):.2e}")
    b = r["bounds"]
    lines.append(f"Reuss <= C <= Voigt: margins {b['reuss_margin']:.2e} / {b['voigt_margin']:.2e} (< 0: outside the bound), "
                 f"{r['dependent_nodes']} dependent nodes, {r['excluded_nodes']} tie slaves left out, {r['seconds']:.1f} s")
    if "solver" in r:
        lines.append(f"solver {', '.join(r['solver'])}: {r['processes']} ccx runs, {r['concurrent']} at a time, "
                     f"{r.get('threads', 1)} thread(s) each, {r['ccx_cpu_seconds']:.1f} s CPU, peak memory {max(r['ccx_peak_rss_mb']):.0f} MiB per run")
    return "\n".join(lines)


def cmd_homogenise(args: argparse.Namespace) -> int:
    """Solve, print, write ``homogenised.json`` (and a report section when ``report.json`` exists)."""
    from wovenflow.export.homogenise import homogenise
    from wovenflow.report.homogenised import add_to_report

    out_dir = Path(args.out_dir)
    result = homogenise(out_dir, solver=args.solver, processes=args.processes, concurrent=args.concurrent,
                        threads=args.threads, timeout=args.timeout)
    add_to_report(out_dir, result)
    if args.json:
        print(json.dumps(result, sort_keys=True))
    else:
        print(format_result(result))
        stderr.print(f"written {out_dir / 'homogenised.json'}")
    return 0
