"""``make bench``: whole-process runs of a workflow, cold / no-op / one tow moved / parameter changes / sweep.

Each case runs ``wovenflow run --json`` in its own process (so peak memory is that process tree's), on
one store per scenario, and the table gives wall time, CPU time, peak RSS, element counts and nodes
computed / cached. Results go to ``benchmarks.json``. Usage::

    python tests/benchmarks/run_benchmarks.py [WORKFLOW] [--scheduler processes]

The default workflow is ``workflows/plain_weave.yaml`` (minutes); pass
``workflows/orthogonal_3d_paper.yaml`` for the paper-sized cell.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _case(name: str, workflow: Path, store: Path, out: Path, scheduler: str, sets: list[str]) -> dict:
    cmd = [sys.executable, "-m", "wovenflow", "--quiet", "run", str(workflow), "--store", str(store), "--out", str(out),
           "--scheduler", scheduler, "--json"]
    for s in sets:
        cmd += ["--set", s]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"benchmark case {name} failed:\n{proc.stderr[-3000:]}")
    record = json.loads(proc.stdout.strip().splitlines()[-1])
    summary = {}
    summary_path = Path(record["out_dir"]) / "summary.json"
    if summary_path.is_file():
        summary = json.loads(summary_path.read_text()).get("assembly_report", {})
    return {
        "case": name,
        "wall_s": round(wall, 2),
        "cpu_s": round((after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), 2),
        "peak_rss_mib": round(after.ru_maxrss / 1024, 1),
        "computed": sum(v["computed"] for v in record["stages"].values()),
        "cached": sum(v["cached"] for v in record["stages"].values()),
        "hexahedra": summary.get("hexahedra"),
        "tets": summary.get("tets"),
        "cohesive": (summary.get("coh8") or 0) + (summary.get("coh6") or 0),
        "stage_seconds": {k: v["seconds"] for k, v in record["stages"].items()},
    }


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("workflow", nargs="?", default=str(ROOT / "workflows" / "plain_weave.yaml"))
    parser.add_argument("--scheduler", default="processes")
    args = parser.parse_args()
    workflow = Path(args.workflow).resolve()
    work = Path(tempfile.mkdtemp(prefix="wovenflow-bench-"))
    store = work / "store"
    rows = [
        _case("cold", workflow, store, work / "out", args.scheduler, []),
        _case("no-op rerun", workflow, store, work / "out", args.scheduler, []),
    ]
    import wovenflow

    first_tow = wovenflow.api.tow_sources(wovenflow.load_workflow(workflow), workflow.parent)[0].name
    rows.append(_case("one tow moved 0.01", workflow, store, work / "out", args.scheduler,
                      [f"geometry.generator.moves={{{first_tow}: [0.0, 0.0, 0.01]}}"]))
    wf = wovenflow.load_workflow(workflow)
    rows.append(_case("fiber_element_size x1.1", workflow, store, work / "out", args.scheduler,
                      [f"tows.fiber_element_size={wf.tows.fiber_element_size * 1.1:.4f}"]))
    rows.append(_case("matrix.edge_length x1.1", workflow, store, work / "out", args.scheduler,
                      [f"matrix.edge_length={wf.matrix.edge_length * 1.1:.4f}"]))
    rows.append(_case("cold, distributed 2 workers", workflow, work / "store-dist", work / "out-dist", "distributed", []))
    machine = {
        "host": platform.node(), "cpu": platform.processor() or platform.machine(), "cores": os.cpu_count(),
        "python": platform.python_version(), "workflow": str(workflow.relative_to(ROOT)) if workflow.is_relative_to(ROOT) else str(workflow),
    }
    try:
        import importlib.metadata as md

        machine["versions"] = {d: md.version(d) for d in ("wovenflow", "numpy", "trimesh", "pytetwild", "manifold3d", "dask", "zarr")}
    except Exception:  # pragma: no cover
        pass
    print(f"machine: {json.dumps(machine)}")
    header = ("case", "wall_s", "cpu_s", "peak_rss_mib", "computed", "cached", "hexahedra", "tets", "cohesive")
    print(" | ".join(f"{h:>12}" for h in header))
    for row in rows:
        print(" | ".join(f"{row[h]!s:>12}" for h in header))
    slowest = max(rows[0]["stage_seconds"].items(), key=lambda kv: kv[1])
    print(f"cold run per-stage seconds: {json.dumps(rows[0]['stage_seconds'])}; slowest stage: {slowest[0]}")
    (ROOT / "benchmarks.json").write_text(json.dumps({"machine": machine, "rows": rows}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
