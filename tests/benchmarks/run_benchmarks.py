"""``make bench``: the benchmarks, each case a whole process; one table, ``benchmarks.json``.

Cases (``--cases`` picks a subset, by name):

``cold``        cold run of the workflow (default scheduler, fresh store)
``noop``        the same run again (everything cached)
``move``        one tow moved by 0.01 mm (a ``geometry.generator.moves`` entry), rerun
``fiber``       ``tows.fiber_element_size`` x 1.1, rerun
``edge``        ``matrix.edge_length`` x 1.1, rerun (must run no tow task)
``sweep``       ``wovenflow sweep`` over fiber element sizes 0.4, 0.3, 0.2 on a fresh store, against
                three separate cold runs (one fresh store each; the workflow's own size is the ``cold``
                case when that ran too)
``dask``        the cold run on a 2-worker dask LocalCluster (``--scheduler distributed --workers 2``)
``scaling``     the per-tow stages only (``tow_stages.py``) on 1, 4 and 16 tessellated unit cells
                (``--cells``), on 1 and 2 worker processes: the curve and the parallel efficiency
``deck``        deck-writing throughput: elements / s of the Abaqus and CalculiX decks of the cold run
``tcp``         the plain weave tessellated 2 x 2 on a real cluster (``tcp_cluster.py``): ``dask scheduler`` and 2
                ``dask worker`` processes started by their command line, ``--scheduler tcp://...``, one worker
                killed (``SIGKILL``) once ``tow_mesh`` runs and a replacement started; the run must finish and
                ``wovenflow cache verify`` pass (always the plain weave: the case is about the lost worker)
``forecast``    ``plan --workers`` against measured runs (``plan_prediction.py``): the plain weave tessellated
                2 x 2, cold on 1 worker (store A) then on 2 (store B); the forecast from A's records for 1,
                2, 4, 16 and 64 workers, its error against both runs, and the predicted curve
``global``      the global stages (``global_stages.py``): a 2 x 2 plain weave (matrix in 2 x 2 blocks) end to end,
                then its join, assembly and export each replayed in a fresh process (wall, CPU, peak memory,
                elements); and the export of models of 1, 4 and 16 paper cells (``--cells``), tiled from
                ``workflows/orthogonal_3d.yaml``'s model, with the deck rates

Every ``wovenflow`` case reports wall time, CPU time of the process tree, peak memory (the largest
process, ``ru_maxrss``, and the sum over the process tree, sampled), element counts and nodes computed
/ cached; the cold run adds the per-stage seconds (sum of task times) so the slowest stage shows.

Usage::

    python tests/benchmarks/run_benchmarks.py                 # the paper cell (workflows/orthogonal_3d_paper.yaml)
    python tests/benchmarks/run_benchmarks.py --quick         # plain weave, cells 1 and 4: a few minutes
    python tests/benchmarks/run_benchmarks.py --cases cold noop edge --workflow workflows/orthogonal_3d.yaml
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
PAPER = ROOT / "workflows" / "orthogonal_3d_paper.yaml"
QUICK = ROOT / "workflows" / "plain_weave.yaml"
ALL_CASES = ("cold", "noop", "move", "fiber", "edge", "sweep", "dask", "tcp", "scaling", "deck", "forecast", "global")
#: The end-to-end 2 x 2 model of the ``global`` case (a paper cell's 2 x 2 needs hours of fTetWild).
GLOBAL_SETS = ["geometry.generator.tessellate=[2, 2]", "matrix.blocks=[2, 2, 1]"]
TOW_STAGES = ("tow_surface", "surface_depenetrate", "tow_profiles", "tow_mesh", "mesh_depenetrate", "touch")
SWEEP_SIZES = ("0.4", "0.3", "0.2")
#: Environment of the benchmarked processes (``--snapshot`` puts a frozen copy of ``src`` first on the path).
_ENV: dict[str, str] = dict(os.environ)


class _TreeMemory:
    """Sample the RSS of a process and its descendants (psutil) until stopped.

    ``peak``: the largest sum over the tree, ``largest``: the largest single process, both in MiB.
    """

    def __init__(self, pid: int, interval: float = 0.25) -> None:
        self.pid, self.interval, self.peak, self.largest = pid, interval, 0.0, 0.0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        try:
            import psutil
        except ImportError:  # pragma: no cover - psutil comes with distributed
            return
        try:
            root = psutil.Process(self.pid)
        except psutil.Error:
            return
        while not self._stop.is_set():
            total = 0
            try:
                for proc in [root, *root.children(recursive=True)]:
                    with contextlib.suppress(psutil.Error):
                        rss = proc.memory_info().rss
                        total += rss
                        self.largest = max(self.largest, rss / 2**20)
            except psutil.Error:
                break
            self.peak = max(self.peak, total / 2**20)
            self._stop.wait(self.interval)

    def __enter__(self) -> _TreeMemory:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=2)


def _process(cmd: list[str]) -> tuple[str, dict[str, float]]:
    """Run ``cmd`` (cwd = repo root); return its stdout and wall / CPU / memory figures."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_ENV)
    with _TreeMemory(proc.pid) as memory:
        out, err = proc.communicate()
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"benchmark command failed ({proc.returncode}): {' '.join(cmd)}\n{err[-4000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    # ru_maxrss of RUSAGE_CHILDREN is the largest child of this whole script so far: this command's own only
    # when it grew; otherwise the sampled largest process. Workers reset their high-water mark at each task
    # (runtime/taskmemory.py), so their ru_maxrss covers their last task only: the sampled figure may be larger
    largest = max(after.ru_maxrss / 1024 if after.ru_maxrss > before.ru_maxrss else 0.0, memory.largest)
    return out, {"wall_s": round(wall, 2), "cpu_s": round(cpu, 2),
                 "peak_rss_mib": round(largest, 1), "peak_tree_mib": round(memory.peak, 1)}


def _wovenflow(command: str, workflow: Path, store: Path, out: Path, scheduler: str | None, workers: int | None,
               sets: list[str], extra: list[str] | None = None) -> tuple[Any, dict[str, float]]:
    cmd = [sys.executable, "-m", "wovenflow", "--quiet", command, str(workflow), "--store", str(store), "--out", str(out),
           "--json", *(extra or [])]
    if scheduler:
        cmd += ["--scheduler", scheduler]
    if workers:
        cmd += ["--workers", str(workers)]
    for s in sets:
        cmd += ["--set", s]
    stdout, figures = _process(cmd)
    return json.loads(stdout.strip().splitlines()[-1]), figures


def _summary(record: dict[str, Any]) -> dict[str, Any]:
    path = Path(record["out_dir"]) / "summary.json"
    return json.loads(path.read_text()) if path.is_file() else {}


def _row(name: str, record: dict[str, Any], figures: dict[str, float]) -> dict[str, Any]:
    report = _summary(record).get("assembly_report", {})
    stages = record["stages"]
    return {
        "case": name, **figures,
        "hexahedra": report.get("hexahedra"), "tets": report.get("tets"),
        "cohesive": (report.get("coh8") or 0) + (report.get("coh6") or 0),
        "computed": sum(v["computed"] for v in stages.values()),
        "cached": sum(v["cached"] for v in stages.values()),
        "tow_tasks_run": sum(stages.get(s, {}).get("computed", 0) for s in TOW_STAGES),
        "stage_seconds": {k: v["seconds"] for k, v in stages.items()},
        "stage_computed": {k: v["computed"] for k, v in stages.items()},
        "status": record["status"],
    }


def _machine(workflow: Path) -> dict[str, Any]:
    import importlib.metadata as md

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        memory = round(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30, 1)
    except (ValueError, OSError):  # pragma: no cover
        memory = None
    versions = {}
    for dist in ("wovenflow", "numpy", "scipy", "trimesh", "pytetwild", "manifold3d", "libigl", "dask", "distributed", "zarr"):
        try:
            versions[dist] = md.version(dist)
        except md.PackageNotFoundError:
            versions[dist] = None
    return {"host": platform.node(), "cpu": cpu, "cores": os.cpu_count(), "memory_gib": memory,
            "python": platform.python_version(), "platform": platform.platform(),
            "workflow": str(workflow.relative_to(ROOT)) if workflow.is_relative_to(ROOT) else str(workflow),
            "versions": versions}


def _first(workflow: Path, role: str) -> str:
    import wovenflow
    from wovenflow.wiring import tow_sources

    sources = tow_sources(wovenflow.load_workflow(workflow), workflow.parent)
    return next((s.name for s in sources if s.role == role), sources[0].name)


def _tessellate(cells: int) -> str:
    side = round(cells ** 0.5)
    if side * side != cells:
        raise SystemExit(f"--cells takes square numbers (1, 4, 16, ...), got {cells}")
    return f"geometry.generator.tessellate=[{side}, {side}]"


def _scaling(workflow: Path, cells: list[int], workers: list[int]) -> list[dict[str, Any]]:
    rows = []
    for n in cells:
        for w in workers:
            cmd = [sys.executable, str(HERE / "tow_stages.py"), str(workflow), "--workers", str(w), "--set", _tessellate(n)]
            stdout, figures = _process(cmd)
            record = json.loads(stdout.strip().splitlines()[-1])
            task_seconds = sum(v["seconds"] for v in record["stages"].values())
            load_seconds = sum(v.get("load_seconds", 0.0) for v in record["stages"].values())
            rows.append({"cells": n, "workers": w, "tows": record["tows"], "elements": record["elements"], **figures,
                         "stage_wall_s": record["wall_seconds"], "task_seconds": round(task_seconds, 2),
                         "load_seconds": round(load_seconds, 2),
                         "stages": record["stages"], "source": record.get("source")})
    by = {(r["cells"], r["workers"]): r for r in rows}
    base = min(cells)
    for r in rows:
        one = by.get((r["cells"], 1))
        if one and r["workers"] > 1:
            r["parallel_efficiency"] = round(one["stage_wall_s"] / (r["workers"] * r["stage_wall_s"]), 3)
        ref = by.get((base, r["workers"]))
        if ref and ref["elements"]:
            # time per element relative to the smallest case: 1.0 = linear scaling
            r["relative_time_per_element"] = round(
                (r["stage_wall_s"] / r["elements"]) / (ref["stage_wall_s"] / ref["elements"]), 3)
    return rows


def _global(mode: str, work: Path, args: list[str]) -> list[dict[str, Any]]:
    """Rows of ``global_stages.py MODE`` on the store ``work/store-global``."""
    stdout, _ = _process([sys.executable, str(HERE / "global_stages.py"), "--store", str(work / "store-global"), mode, *args])
    rows: list[dict[str, Any]] = json.loads(stdout.strip().splitlines()[-1])["rows"]
    return rows


def _print_global(result: dict[str, Any]) -> None:
    g = result["global"]
    for r in g["stages"] + g.get("tiled", []):
        decks = ", ".join(f"{k} {v / 1e6:.2f} M/10 s" for k, v in r.get("deck_rate_per_10s", {}).items())
        print(f"global stage {r['node']:>10}: {r['elements']} elements, {r['wall_s']} s wall ({r['run_s']} s run), "
              f"{r['cpu_s']} s CPU, peak {r['peak_mib']} MiB ({r['anon_mib']} MiB anonymous)" + (f"; {decks}" if decks else ""))


def _print(result: dict[str, Any]) -> None:
    machine = result["machine"]
    print(f"machine: {machine['host']} | {machine['cpu']} | {machine['cores']} cores | {machine['memory_gib']} GiB | "
          f"python {machine['python']} | {machine['platform']}")
    print("versions: " + ", ".join(f"{k} {v}" for k, v in machine["versions"].items()))
    print(f"workflow: {machine['workflow']}")
    header = ("case", "wall_s", "cpu_s", "peak_rss_mib", "peak_tree_mib", "hexahedra", "tets", "cohesive",
              "computed", "cached", "tow_tasks_run")
    widths = [max(len(h), 26 if h == "case" else 9) for h in header]
    print(" | ".join(h.rjust(w) for h, w in zip(header, widths, strict=True)))
    for row in result["rows"]:
        print(" | ".join(str(row.get(h, "")).rjust(w) for h, w in zip(header, widths, strict=True)))
    cold = next((r for r in result["rows"] if r["case"] == "cold"), None)
    if cold:
        stages = cold["stage_seconds"]
        total = sum(stages.values()) or 1.0
        slowest = max(stages, key=stages.get)
        print("cold run, per stage (task seconds summed over nodes, share): " + ", ".join(
            f"{k} {v:.1f}s ({100 * v / total:.0f}%)" for k, v in stages.items()) + f"; slowest: {slowest}")
    if "sweep" in result:
        s = result["sweep"]
        print(f"sweep of fiber_element_size {', '.join(SWEEP_SIZES)}: {s['sweep_wall_s']} s as one sweep vs "
              f"{s['separate_wall_s']} s as three cold runs ({s['saving_percent']}% saved)")
    for r in result.get("scaling", []):
        extra = f", parallel efficiency {r['parallel_efficiency']:.0%}" if "parallel_efficiency" in r else ""
        print(f"per-tow stages, {r['cells']:>2} cell(s), {r['workers']} worker(s): {r['tows']} tows, {r['elements']} "
              f"elements, {r['stage_wall_s']} s wall ({r['task_seconds']} s in tasks, {r.get('load_seconds', 0.0)} s loading "
              f"inputs), peak {r['peak_tree_mib']} MiB, "
              f"time/element x{r.get('relative_time_per_element', 1.0)}{extra}")
    if "tcp" in result:
        t = result["tcp"]
        print(f"tcp cluster ({t['workers']} dask workers, {t['cells']} plain weave cells, {t['elements']} elements): "
              f"{t['wall_s']} s wall, {t['cpu_s']} s CPU, peak MiB per process {t['peak_mib']}, worker killed at "
              f"{t['killed_at_s']} s ({t['kill_stage']} under way), {t['tasks_rerun']} task(s) rerun, "
              f"{t['computed']} computed / {t['cached']} cached, status {t['status']}, cache verify exit {t['verify_exit']}")
    if "forecast" in result:
        print("plan --workers, predicted against measured:\n" + result["forecast"]["table"].rstrip())
    if "global" in result:
        _print_global(result)
    if "deck" in result:
        d = result["deck"]
        print(f"deck writing: {d['elements']} elements; " + ", ".join(
            f"{k} {v['seconds']} s = {v['elements_per_10s'] / 1e6:.2f} M elements / 10 s" for k, v in d["files"].items()))


def _tcp_case(work: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """The ``tcp`` case (``tcp_cluster.py`` in ``work``): its JSON record and its row of the table."""
    stdout, figures = _process([sys.executable, str(HERE / "tcp_cluster.py"), str(QUICK), "--cells", "4",
                                "--workers", "2", "--work", str(work)])
    tcp = json.loads(stdout.strip().splitlines()[-1])
    row = {"case": "tcp cluster x2, 2x2 plain weave, a worker killed", **figures,
           "peak_rss_mib": max(tcp["peak_mib"].values()), "computed": tcp["computed"], "cached": tcp["cached"],
           "cpu_s": tcp["cpu_s"], "wall_s": tcp["wall_s"]}
    return tcp, row


def _forecast_case(work: Path) -> dict[str, Any]:
    """The ``forecast`` case (``plan_prediction.py`` in ``work``): its JSON record with the printed table."""
    stdout, _ = _process([sys.executable, str(HERE / "plan_prediction.py"), "--work", str(work), "--remeasure"])
    record: dict[str, Any] = json.loads((work / "plan_prediction.json").read_text())
    record["table"] = stdout
    return record


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--workflow", help=f"workflow file (default {PAPER.relative_to(ROOT)})")
    parser.add_argument("--quick", action="store_true", help=f"{QUICK.relative_to(ROOT)}, cells 1 and 4")
    parser.add_argument("--cases", nargs="*", choices=ALL_CASES, help="which cases (default: all)")
    parser.add_argument("--scheduler", help="scheduler of the wovenflow cases (default: the workflow's, processes)")
    parser.add_argument("--cells", help="unit cells for the scaling curve, comma separated (default 1,4,16)")
    parser.add_argument("--output", default=str(ROOT / "benchmarks.json"))
    parser.add_argument("--work", help="folder for the stores and outputs (default: a new temporary folder)")
    parser.add_argument("--snapshot", action="store_true",
                        help="run a frozen copy of src/ (edits to the checkout during the run then change no cache key)")
    args = parser.parse_args(argv)
    workflow = Path(args.workflow or (QUICK if args.quick else PAPER)).resolve()
    cases = list(args.cases or ALL_CASES)
    cells = [int(c) for c in (args.cells or ("1,4" if args.quick else "1,4,16")).split(",")]
    work = Path(args.work or tempfile.mkdtemp(prefix="wovenflow-bench-"))
    work.mkdir(parents=True, exist_ok=True)
    store, out = work / "store", work / "out"
    if args.snapshot:
        import shutil

        frozen = work / "src"
        shutil.rmtree(frozen, ignore_errors=True)
        shutil.copytree(ROOT / "src", frozen, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
        _ENV["PYTHONPATH"] = os.pathsep.join([str(frozen), *filter(None, [os.environ.get("PYTHONPATH")])])
    sched = args.scheduler
    result: dict[str, Any] = {"machine": _machine(workflow), "rows": [], "cases": cases,
                              "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    rows = result["rows"]
    needs_cold = any(c in cases for c in ("cold", "noop", "move", "fiber", "edge", "deck"))

    def log(msg: str) -> None:
        print(f"[{time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)

    def case(name: str, sets: list[str], *, store_dir: Path = store, out_dir: Path = out, scheduler: str | None = sched,
             workers: int | None = None) -> dict[str, Any]:
        log(f"case {name} ...")
        record, figures = _wovenflow("run", workflow, store_dir, out_dir, scheduler, workers, sets)
        row = _row(name, record, figures)
        rows.append(row)
        log(f"case {name}: {row['wall_s']} s")
        return row

    def save() -> None:
        Path(args.output).write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")

    if needs_cold:
        case("cold", [])
        save()
    if "noop" in cases:
        case("noop rerun", [])
    if "move" in cases:
        tow = _first(workflow, "weft")
        case(f"one tow moved 0.01 ({tow})", [f"geometry.generator.moves={{{tow}: [0.0, 0.0, 0.01]}}"],
             out_dir=work / "out-move")
    import wovenflow

    wf = wovenflow.load_workflow(workflow)
    if "fiber" in cases:
        case("tows.fiber_element_size x1.1", [f"tows.fiber_element_size={wf.tows.fiber_element_size * 1.1:.4f}"],
             out_dir=work / "out-fiber")
    if "edge" in cases:
        case("matrix.edge_length x1.1", [f"matrix.edge_length={wf.matrix.edge_length * 1.1:.4f}"],
             out_dir=work / "out-edge")
    save()
    if "sweep" in cases:
        log("case sweep ...")
        records, figures = _wovenflow("sweep", workflow, work / "store-sweep", work / "out-sweep", sched, None, [],
                                      ["--vary", f"tows.fiber_element_size={','.join(SWEEP_SIZES)}"])
        sweep_row = {"case": f"sweep fiber {'/'.join(SWEEP_SIZES)}", **figures,
                     "computed": sum(sum(v["computed"] for v in r["stages"].values()) for r in records),
                     "cached": sum(sum(v["cached"] for v in r["stages"].values()) for r in records)}
        rows.append(sweep_row)
        separate = []
        cold_row = next((r for r in rows if r["case"] == "cold"), None)
        for size in SWEEP_SIZES:
            if cold_row is not None and float(size) == wf.tows.fiber_element_size:
                # the same configuration on a fresh store: the cold case already measured it
                separate.append(cold_row)
                log(f"cold, fiber {size} (alone): the cold case, {cold_row['wall_s']} s")
                continue
            separate.append(case(f"cold, fiber {size} (alone)", [f"tows.fiber_element_size={size}"],
                                 store_dir=work / f"store-fiber-{size}", out_dir=work / f"out-fiber-{size}"))
        total = sum(r["wall_s"] for r in separate)
        result["sweep"] = {"sweep_wall_s": figures["wall_s"], "separate_wall_s": round(total, 2),
                           "saving_percent": round(100 * (1 - figures["wall_s"] / total), 1) if total else None}
        save()
    if "dask" in cases:
        case("cold, dask LocalCluster x2", [], store_dir=work / "store-dask", out_dir=work / "out-dask",
             scheduler="distributed", workers=2)
        save()
    if "tcp" in cases:
        log("case tcp cluster, a worker killed ...")
        result["tcp"], row = _tcp_case(work / "tcp")
        rows.append(row)
        log("case tcp: {wall_s} s, worker killed at {killed_at_s} s, {tasks_rerun} task(s) rerun".format(**result["tcp"]))
        save()
    if "deck" in cases and rows and rows[0]["case"] == "cold":
        summary = _summary({"out_dir": str(out)})
        seconds = summary.get("export_seconds", {})
        report = summary.get("assembly_report", {})
        elements = sum(int(report.get(k) or 0) for k in ("hexahedra", "wedges", "tets", "coh8", "coh6"))
        result["deck"] = {"elements": elements, "files": {
            name: {"seconds": s, "elements_per_10s": round(10 * elements / s) if s else None,
                   "bytes": (out / name).stat().st_size if (out / name).is_file() else None}
            for name, s in seconds.items() if name.endswith(".inp")}}
        save()
    if "global" in cases:
        log("case global: 2 x 2 plain weave end to end ...")
        record, figures = _wovenflow("run", QUICK, work / "store-global", work / "out-global", sched, None, GLOBAL_SETS)
        rows.append(_row("2x2 plain weave, end to end", record, figures))
        result["global"] = {"end_to_end": rows[-1], "stages": _global("replay", work, [str(QUICK), *[
            a for s in GLOBAL_SETS for a in ("--set", s)]])}
        log(f"case global: exports of {cells} paper cells (tiled) ...")
        result["global"]["tiled"] = _global("tiled", work, ["--cells", ",".join(map(str, cells))])
        save()
    if "scaling" in cases:
        log(f"case scaling, cells {cells} ...")
        result["scaling"] = _scaling(workflow, cells, [1, 2])
        save()
    if "forecast" in cases:
        log("case forecast (plan --workers against 1- and 2-worker cold runs of the plain weave 2 x 2) ...")
        result["forecast"] = _forecast_case(work / "forecast")
        save()
    result["finished"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    result["work"] = str(work)
    save()
    _print(result)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
