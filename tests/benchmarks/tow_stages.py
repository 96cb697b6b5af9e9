"""The per-tow stages alone (no matrix, assembly or export), on a pool of worker processes.

Used by ``run_benchmarks.py`` for the scaling curve (1, 4, 16 tessellated unit cells) and the parallel
efficiency of the tow stages on 2 processes, and on its own to time or profile them::

    python tests/benchmarks/tow_stages.py WORKFLOW [--set key=value ...] [--workers 2] [--profile out.txt]

It calls the same stage adapters as the pipeline (``wovenflow.<package>.tasks.run_<stage>``) with the same
inputs and config slices (``wovenflow.wiring``), scheduled by their dependencies (a tow's contact
nodes start as soon as its neighbours' inputs exist, as with dask), without the store. As in the
pipeline, tasks pass names, not arrays: each task pickles its result to a scratch folder and loads its
inputs from there itself (the pipeline's tasks read theirs from the store), so no central process
copies every neighbour's mesh to every task. What it measures is the stage code plus those loads.
Prints one JSON object (last line): per-stage task seconds (sum, mean, max; wall and CPU of the stage
function; ``load_seconds`` and ``load_mib`` of its inputs), wall time, tow and element counts.
"""

from __future__ import annotations

import argparse
import cProfile
import dataclasses
import hashlib
import io
import json
import os
import pickle
import pstats
import shutil
import sys
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Any

PER_TOW = ("tow_surface", "surface_depenetrate", "tow_profiles", "tow_mesh", "mesh_depenetrate", "touch")

_PROFILER: cProfile.Profile | None = None


def _load(path: str) -> Any:
    with open(path, "rb") as f:
        return pickle.load(f)


def _save(value: Any, path: Path) -> str:
    partial = path.with_suffix(".part")
    with open(partial, "wb") as f:
        pickle.dump(value, f, protocol=pickle.HIGHEST_PROTOCOL)
    partial.replace(path)
    return str(path)


def _task(
    stage: str, input_paths: dict[str, list[str]], params: dict[str, Any], context: dict[str, Any], out: str
) -> tuple[str, float, float, float, int]:
    """Load the inputs, run the stage, save its result to ``out``: (path, seconds, CPU, load seconds, bytes)."""
    from wovenflow.wiring import adapter

    fn = adapter(stage)
    loading = time.perf_counter()
    inputs = {name: [_load(p) for p in paths] for name, paths in input_paths.items()}
    loaded = sum(os.path.getsize(p) for paths in input_paths.values() for p in paths)
    load_seconds = time.perf_counter() - loading
    start, cpu = time.perf_counter(), time.process_time()
    if _PROFILER is not None:
        _PROFILER.enable()
    try:
        result = fn(inputs, params, context)
    finally:
        if _PROFILER is not None:
            _PROFILER.disable()
    seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
    return _save(result, Path(out)), seconds, cpu, load_seconds, loaded


class _Inline(Executor):
    """Run tasks in this process (``workers=0``): for profiling."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future[Any]:
        future: Future[Any] = Future()
        future.set_result(fn(*args, **kwargs))
        return future


def run_tow_stages(workflow: str | Path, overrides: Iterable[str] = (), workers: int = 2,
                   tows: Iterable[str] | None = None) -> dict[str, Any]:
    """Run the per-tow stages of ``workflow``; return timings and counts (see the module docstring).

    ``tows`` restricts the contact stages to those tows (their neighbours are still meshed). The
    results go to a temporary folder, removed at the end.
    """
    folder = Path(tempfile.mkdtemp(prefix="tow-stages-"))
    try:
        return _run_tow_stages(folder, workflow, overrides, workers, tows)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _run_tow_stages(folder: Path, workflow: str | Path, overrides: Iterable[str], workers: int,
                    tows: Iterable[str] | None) -> dict[str, Any]:
    from dask.multiprocessing import get_context

    from wovenflow.config.loading import load_workflow_file
    from wovenflow.geometry.tasks import run_neighbours
    from wovenflow.runtime.schedulers import WORKER_ENVIRON, environ_defaults
    from wovenflow.wiring import geometry_requests, model_requests, tow_sources

    wall0 = time.perf_counter()
    wf, base_dir, _ = load_workflow_file(workflow, list(overrides))
    sources = tow_sources(wf, base_dir)
    phase1 = geometry_requests(wf, base_dir, sources)
    by_label = {r.label: r for r in phase1}
    seconds: dict[str, list[float]] = defaultdict(list)
    cpu_seconds: dict[str, float] = defaultdict(float)
    load_seconds: dict[str, float] = defaultdict(float)
    load_bytes: dict[str, int] = defaultdict(int)
    results: dict[str, str] = {}  # label -> the pickle of its result in ``folder``
    scratch = {"scratch_dir": str(Path.cwd())}

    def output(label: str) -> str:
        return str(folder / (hashlib.sha1(label.encode()).hexdigest()[:16] + ".pkl"))

    domain_req = by_label["domain"]
    results["domain"], *_ = _task("domain", {}, dict(domain_req.params), {**scratch, "files": domain_req.files},
                                  output("domain"))
    # the processes scheduler's workers: dask's start method (spawn) and environment (one BLAS thread)
    pool: Executor = ProcessPoolExecutor(workers, mp_context=get_context()) if workers > 0 else _Inline()
    with environ_defaults(WORKER_ENVIRON), pool:
        def run_wave(requests: list[Any], ready: Callable[[Any], bool]) -> None:
            pending = list(requests)
            running: dict[Future[Any], Any] = {}
            while pending or running:
                still = []
                for r in pending:
                    if ready(r):
                        inputs = {name: [results[label] for label in labels] for name, labels in r.inputs.items()}
                        context = {**scratch, "files": dict(r.files), "label": r.label, "tow": r.tow}
                        running[pool.submit(_task, r.stage.name, inputs, dict(r.params), context, output(r.label))] = r
                    else:
                        still.append(r)
                pending = still
                if not running:
                    if pending:
                        raise RuntimeError(f"unschedulable: {[r.label for r in pending][:5]}")
                    break
                done, _ = wait(list(running), return_when=FIRST_COMPLETED)
                for future in done:
                    r = running.pop(future)
                    results[r.label], dt, cpu, load, size = future.result()
                    seconds[r.stage.name].append(dt)
                    cpu_seconds[r.stage.name] += cpu
                    load_seconds[r.stage.name] += load
                    load_bytes[r.stage.name] += size

        def inputs_ready(r: Any) -> bool:
            return all(label in results for labels in r.inputs.values() for label in labels)

        run_wave([r for r in phase1 if r.stage.name == "tow_surface"], inputs_ready)
        # with the domain, as the pipeline does: a box domain splits the matrix into blocks (model_requests)
        neighbours = run_neighbours({"tows": [_load(results[f"tow_surface[{s.name}]"]) for s in sources],
                                     "domain": [_load(results["domain"])]}, by_label["neighbours"].params, scratch)
        wanted = set(tows) if tows is not None else None
        requests = [r for r in model_requests(wf, neighbours) if r.tow is not None]
        if wanted is not None:
            keep = set(wanted)
            for name in wanted:
                keep |= set(neighbours.neighbours_of(name))
            requests = [r for r in requests if r.tow in keep and (
                r.stage.name not in ("mesh_depenetrate", "touch") or r.tow in wanted)]
            # touch of a wanted tow reads the undepenetrated meshes of the neighbours not wanted
            def swap(label: str) -> str:
                return label if label.split("[")[1][:-1] in wanted else label.replace("mesh_depenetrate", "tow_mesh")

            requests = [dataclasses.replace(r, inputs={**r.inputs, "neighbours": tuple(map(swap, r.inputs["neighbours"]))})
                        if r.stage.name == "touch" else r for r in requests]
        run_wave(requests, inputs_ready)
    wall = time.perf_counter() - wall0
    hexes = 0
    for label, path in results.items():
        if label.startswith("mesh_depenetrate["):
            mesh = _load(path)
            hexes += len(mesh.hexahedra) + len(mesh.wedges)
    stages = {s: {"tasks": len(v), "seconds": round(sum(v), 3), "mean": round(sum(v) / len(v), 4),
                  "max": round(max(v), 3), "cpu_seconds": round(cpu_seconds[s], 3),
                  "load_seconds": round(load_seconds[s], 3), "load_mib": round(load_bytes[s] / 2**20, 1)}
              for s, v in seconds.items() if v}
    import wovenflow

    return {"workflow": str(workflow), "source": str(Path(wovenflow.__file__).parent), "overrides": list(overrides),
            "workers": workers, "tows": len(sources),
            "elements": hexes, "wall_seconds": round(wall, 3), "stages": stages}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("workflow")
    parser.add_argument("--set", action="append", default=[], dest="overrides", metavar="KEY=VALUE")
    parser.add_argument("--workers", type=int, default=2, help="worker processes (0: in this process)")
    parser.add_argument("--tows", nargs="*", help="only these tows' contact stages")
    parser.add_argument("--profile", help="profile the stages in this process (implies --workers 0); write the table here")
    args = parser.parse_args(argv)
    global _PROFILER
    if args.profile:
        _PROFILER = cProfile.Profile()
        args.workers = 0
    record = run_tow_stages(args.workflow, args.overrides, args.workers, args.tows)
    if _PROFILER is not None:
        text = io.StringIO()
        stats = pstats.Stats(_PROFILER, stream=text)
        stats.sort_stats("cumulative").print_stats(40)
        stats.sort_stats("tottime").print_stats(30)
        Path(args.profile).write_text(text.getvalue(), encoding="utf-8")
    print(json.dumps(record, sort_keys=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
