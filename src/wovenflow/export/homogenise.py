"""``wovenflow homogenise``: solve the six periodic load cases and report the effective stiffness.

``homogenise(out_dir)`` runs CalculiX on ``model_ccx_periodic.inp`` (six ``*Static`` steps, split over
concurrent runs) and
reads, per step, the ``RF`` of the + face nodes, the displacements of the boundary nodes and the total
strain energy. With ``periodic.npz`` (:mod:`wovenflow.export.periodic_data`) it builds

* the volume-averaged stress ``<sigma>[j, a] = sum_n x_n[a] RF_j(n) / V`` over every node (V = the box
  volume; voids count as zero stress). ``RF`` is the nodal force of the elements, so this sum is exactly
  ``integral sigma dV`` of the solids (``sum_n x_n (x) grad N_n = I`` in every element), whatever ties and
  equations carry. Column ``k`` of the 6x6 stiffness is ``C = <sigma>_k / eps0`` (Voigt order 11, 22, 33,
  12, 13, 23, engineering shear). The reaction of the reference nodes (``sum shift_n RF(n)`` over the + face
  nodes) is reported beside it: it misses what ties carry into the + face nodes from slaves off the face;
* the energy (Hill-Mandel) check of each case: the solver's strain energy ``W`` against ``V eps0 <sigma>_k(k) / 2``
  (they differ by half the work of the nodal forces on the fluctuation, 0 for an exactly periodic field);
* the symmetry error ``max_ij |C_ij - C_ji| / sqrt(C_ii C_jj)``, the smallest eigenvalue of ``(C + C^T)/2``;
* the engineering constants from ``S = C^-1``: ``E_i = 1/S_ii``, ``G_12 = 1/S_44`` ..., ``nu_ij = -S_ji E_i``;
* the Voigt / Reuss check: ``C_reuss <= C <= C_voigt`` (smallest eigenvalues of the differences, relative),
  both times the solid fraction of the box (a mesh that leaves voids in the box is softer by that much);
* the periodicity check: for each - face node, ``u`` at its image on the + face (interpolated) minus ``u`` at
  the node minus ``H L_a e_a``, relative to ``eps0 max L``: 0 up to the interpolation error of the + face
  field on the - face nodes (the equations hold the reverse direction exactly).
"""

from __future__ import annotations

import io
import json
import os
import re
import resource
import shutil
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from wovenflow.errors import EngineError, InputError
from wovenflow.export.ccx_periodic import PERIODIC_DECK, case_gradient

__all__ = ["SOLVERS", "engineering_from_stiffness", "homogenise", "parse_periodic_dat", "set_solver", "stiffness_result"]

#: ``--solver`` names and their ``*STATIC, SOLVER=`` values in CalculiX 2.20 (the Debian build links SPOOLES
#: only: PARDISO, PaStiX, TAUCS and SGI are "not linked"). The CalculiX manual (*STATIC): SPOOLES has no
#: out-of-core capability, the system size is limited by RAM; ITERATIVE CHOLESKY (incomplete Cholesky
#: preconditioning) needs additional storage roughly the non-zeros of the matrix; ITERATIVE SCALING
#: (diagonal scaling) is the last resort when short of memory.
SOLVERS = {"spooles": "SPOOLES", "iterative": "ITERATIVE CHOLESKY", "scaling": "ITERATIVE SCALING"}

_FLOAT = r"[-+]?\d*\.?\d+(?:[EeDd][-+]?\d+)?"
_BLOCK = re.compile(rf"^ (forces \(fx,fy,fz\)|displacements \(vx,vy,vz\)|total internal energy) for set (\S+) and time\s+({_FLOAT})", re.M)


def parse_periodic_dat(text: str) -> list[dict[str, Any]]:
    """Per step (in order of time): ``{"RF": {node: (3,)}, "U": {node: (3,)}, "energy": float}``."""
    steps: dict[float, dict[str, Any]] = {}
    heads = list(_BLOCK.finditer(text))
    for k, head in enumerate(heads):
        end = heads[k + 1].start() if k + 1 < len(heads) else len(text)
        body = text[head.end():end].replace("D", "E")
        step = steps.setdefault(float(head.group(3).replace("D", "E")), {"RF": {}, "U": {}, "energy": None})
        if head.group(1).startswith("total"):
            values = re.findall(_FLOAT, body)
            step["energy"] = float(values[0]) if values else None
            continue
        key = "RF" if head.group(1).startswith("forces") else "U"
        for line in body.strip().splitlines():
            parts = line.split()
            if len(parts) == 4:
                step[key][int(parts[0])] = np.array([float(v) for v in parts[1:]])
    return [steps[t] for t in sorted(steps)]


def engineering_from_stiffness(c: np.ndarray) -> dict[str, float]:
    """E1, E2, E3, G12, G13, G23 (MPa), nu12, nu13, nu23 of a 6x6 stiffness (Voigt 11, 22, 33, 12, 13, 23)."""
    s = np.linalg.inv(0.5 * (c + c.T))
    e = 1.0 / np.diag(s)[:3]
    return {
        "E1": float(e[0]), "E2": float(e[1]), "E3": float(e[2]),
        "G12": float(1 / s[3, 3]), "G13": float(1 / s[4, 4]), "G23": float(1 / s[5, 5]),
        "nu12": float(-s[1, 0] * e[0]), "nu13": float(-s[2, 0] * e[0]), "nu23": float(-s[2, 1] * e[1]),
    }


def _vector(table: dict[int, np.ndarray], ids: np.ndarray) -> np.ndarray:
    return np.array([table.get(int(i), np.zeros(3)) for i in ids]).reshape(-1, 3)


def _voigt(sigma: np.ndarray) -> np.ndarray:
    sym = 0.5 * (sigma + sigma.T)
    return np.array([sym[0, 0], sym[1, 1], sym[2, 2], sym[0, 1], sym[0, 2], sym[1, 2]])


def stiffness_result(steps: list[dict[str, Any]], data: dict[str, np.ndarray], info: dict[str, Any]) -> dict[str, Any]:
    """The homogenisation report from parsed ``steps``, ``periodic.npz`` arrays and ``summary.json['periodic']``."""
    if len(steps) != 6:
        raise EngineError(f"the periodic deck solved {len(steps)} of 6 load cases")
    lengths = np.asarray(info["lengths"], dtype=float)
    volume = float(np.prod(lengths))
    eps0 = float(info["eps0"])
    ids = np.concatenate([data["dependent"], data["excluded"]])
    shift = np.concatenate([data["shift"], data["excluded_shift"]])
    c = np.zeros((6, 6))
    c_ref = np.zeros((6, 6))
    energy_rows, period = [], []
    all_ids, all_x = data["all_ids"], data["all_nodes"]
    scale = eps0 * float(lengths.max())
    for k, step in enumerate(steps):
        sigma_ref = np.einsum("na,nj->ja", shift, _vector(step["RF"], ids)) / volume
        sigma = np.einsum("na,nj->ja", all_x, _vector(step["RF"], all_ids)) / volume
        c[:, k] = _voigt(sigma) / eps0
        c_ref[:, k] = _voigt(sigma_ref) / eps0
        h = case_gradient(k, eps0)
        work = 0.5 * volume * float(np.sum(h * sigma))
        w = step["energy"]
        energy_rows.append({"case": k + 1, "solver_energy": w, "stress_work": work,
                            "relative_error": None if not w else abs(work - w) / abs(w)})
        u_node = _vector(step["U"], data["check_node"])
        masters = data["check_masters"]
        u_master = np.stack([_vector(step["U"], masters[:, i]) for i in range(masters.shape[1])], axis=1)
        u_image = np.einsum("ck,ckj->cj", data["check_weights"], u_master)
        jump = np.stack([h[:, a] * lengths[a] for a in data["check_axis"]]) if len(data["check_axis"]) else np.zeros((0, 3))
        resid = np.linalg.norm(u_image - u_node - jump, axis=1) / scale if len(u_node) else np.zeros(1)
        worst = int(np.argmax(resid))
        period.append({"case": k + 1, "max": float(resid.max()), "rms": float(np.sqrt(np.mean(resid**2))),
                       "worst_node": int(data["check_node"][worst]) if len(u_node) else None,
                       "worst_at": data["nodes"][worst].tolist() if len(u_node) else None})
    sym_err = float(np.max(np.abs(c - c.T) / np.sqrt(np.outer(np.diag(c), np.diag(c)))))
    cs = 0.5 * (c + c.T)
    # bounds of the box: the solids' Voigt / Reuss times the solid fraction (voids carry no stress; with
    # voids the scaled Reuss is an estimate, the rigorous lower bound being 0)
    solid = min(1.0, float(info.get("solid_volume", volume)) / volume)
    voigt, reuss = solid * np.asarray(info["voigt"]), solid * np.asarray(info["reuss"])
    norm = float(np.linalg.eigvalsh(cs).max())
    bounds = {
        "voigt_margin": float(np.linalg.eigvalsh(voigt - cs).min()) / norm,
        "reuss_margin": float(np.linalg.eigvalsh(cs - reuss).min()) / norm,
        "below_reuss": float(np.max((np.diag(reuss) - np.diag(cs)) / np.diag(reuss))),
        "above_voigt": float(np.max((np.diag(cs) - np.diag(voigt)) / np.diag(voigt))),
        "diagonal_between": bool(np.all((np.diag(reuss) <= np.diag(cs) * (1 + 1e-5)) & (np.diag(cs) <= np.diag(voigt) * (1 + 1e-5)))),
    }
    return {
        "stiffness": c.tolist(), "reference_stiffness": c_ref.tolist(),
        "reference_difference": float(np.abs(c_ref - c).max() / np.abs(np.diag(c)).max()), "symmetry_error": sym_err, "min_eigenvalue": float(np.linalg.eigvalsh(cs).min()),
        "positive_definite": bool(np.linalg.eigvalsh(cs).min() > 0), "engineering": engineering_from_stiffness(c),
        "energy_check": energy_rows, "periodicity": period, "bounds": bounds,
        "voigt": voigt.tolist(), "reuss": reuss.tolist(), "voigt_engineering": engineering_from_stiffness(voigt),
        "reuss_engineering": engineering_from_stiffness(reuss), "volume": volume, "eps0": eps0,
        "lengths": lengths.tolist(), "solid_fraction": solid, "dependent_nodes": len(data["dependent"]),
        "excluded_nodes": len(data["excluded"]), "max_image_gap": info.get("max_gap"),
    }


def _split_deck(text: str, parts: int) -> list[str]:
    """The deck as ``parts`` decks of consecutive load cases (the model block repeated in each)."""
    marks = [m.start() for m in re.finditer(r"^\*\* load case \d+", text, re.M)]
    head, cases = text[: marks[0]], [text[a:b] for a, b in zip(marks, [*marks[1:], len(text)], strict=True)]
    groups = np.array_split(np.arange(len(cases)), max(1, min(parts, len(cases))))
    return [head + "".join(cases[i] for i in g) for g in groups if len(g)]


def set_solver(deck: str, solver: str | None) -> str:
    """The deck with every ``*Static, solver=...`` card set to ``SOLVERS[solver]`` (None: unchanged).

    Raises
    ------
    InputError
        ``solver`` not one of :data:`SOLVERS`, or the deck has no ``*Static`` card.

    """
    if solver is None:
        return deck
    key = solver.strip().lower()
    if key not in SOLVERS:
        raise InputError(f"unknown CalculiX solver {solver!r}; choose one of {', '.join(SOLVERS)}", field="solver")
    text, n = re.subn(r"^\*Static, solver=.*$", f"*Static, solver={SOLVERS[key]}", deck, flags=re.M | re.I)
    if n == 0:
        raise InputError("the deck has no '*Static, solver=' card", field="solver")
    return text


def _peak_rss(pid: int) -> int:
    """``VmHWM`` (peak resident set, bytes) of a running process, 0 once it is gone."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return 0
    m = re.search(r"^VmHWM:\s+(\d+) kB", status, re.M)
    return 1024 * int(m.group(1)) if m else 0


def _run_ccx(exe: str, decks: list[str], timeout: float, concurrent: int,
             threads: int = 1) -> tuple[list[str], str, dict[str, Any]]:
    """Run the decks, ``concurrent`` ccx processes (``threads`` OpenMP threads each) at a time.

    Returns their ``.dat`` texts, the joint log and ``{"peak_rss": [bytes per run], "cpu_seconds": s}``
    (the peak resident set sampled from ``/proc`` every 0.2 s, so up to 0.2 s of growth before exit may
    be missed; CPU time of the waited children).
    """
    cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    peaks = [0] * len(decks)
    deadline = time.monotonic() + timeout
    with tempfile.TemporaryDirectory(prefix="wovenflow-ccx-") as tmp:
        running: dict[int, subprocess.Popen] = {}
        todo = list(range(len(decks)))
        try:
            while todo or running:
                while todo and len(running) < max(1, concurrent):
                    k = todo.pop(0)
                    (Path(tmp) / f"part{k}.inp").write_text(decks[k])
                    with open(Path(tmp) / f"part{k}.out", "w") as log:
                        running[k] = subprocess.Popen([exe, "-i", f"part{k}"], cwd=tmp, stdout=log,
                                                      stderr=subprocess.STDOUT, env={**os.environ, "OMP_NUM_THREADS": str(threads)})
                for k, proc in list(running.items()):
                    peaks[k] = max(peaks[k], _peak_rss(proc.pid))
                    if proc.poll() is None:
                        continue
                    del running[k]
                    dat = Path(tmp) / f"part{k}.dat"
                    text = dat.read_text(errors="replace") if dat.is_file() else ""
                    if proc.returncode != 0 or "forces" not in text:
                        out = (Path(tmp) / f"part{k}.out").read_text(errors="replace")
                        tail = "\n".join(out.strip().splitlines()[-15:])
                        raise EngineError(f"ccx failed (exit {proc.returncode}):\n{tail}")
                if time.monotonic() > deadline:
                    raise EngineError(f"ccx did not finish within {timeout} s")
                time.sleep(0.2)
        finally:
            for proc in running.values():
                if proc.poll() is None:
                    proc.kill()
                    proc.wait()
        texts = [(Path(tmp) / f"part{k}.dat").read_text(errors="replace") for k in range(len(decks))]
        log_text = "".join((Path(tmp) / f"part{k}.out").read_text(errors="replace") for k in range(len(decks)))
    cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (cpu1.ru_utime + cpu1.ru_stime) - (cpu0.ru_utime + cpu0.ru_stime)
    return texts, log_text, {"peak_rss": peaks, "cpu_seconds": cpu}


def homogenise(out_dir: Path, *, ccx: str = "ccx", timeout: float = 3600, processes: int | None = None,
               solver: str | None = None, concurrent: int | None = None,
               threads: int | None = None) -> dict[str, Any]:
    """Solve ``out_dir/model_ccx_periodic.inp`` and return :func:`stiffness_result` plus ``seconds``.

    The six load cases are split into ``processes`` ccx runs (default: 2 when the machine has 2 cores or
    more, else 1; each refactorises anyway, so splitting costs only the repeated setup), of which
    ``concurrent`` (default: all) run at a time: ``concurrent=1`` bounds the memory to one run's. Each run
    gets ``threads`` OpenMP threads (default: the cores divided among the concurrent runs, at least 1; ccx
    threads its element matrices and result evaluation, so a lone run of a large cell uses them). ``solver``
    (a key of :data:`SOLVERS`) replaces the deck's ``*Static, solver=`` card (default: the deck's).
    Also writes ``out_dir/homogenised.json`` and the solver log ``model_ccx_periodic.log``.

    Raises
    ------
    InputError
        The deck, ``periodic.npz`` or ``summary.json`` missing (export with ``analysis.boundary: periodic``),
        an unknown ``solver``.
    EngineError
        ``ccx`` not found, failed or timed out.

    """
    out_dir = Path(out_dir)
    deck, npz, summary_path = out_dir / PERIODIC_DECK, out_dir / "periodic.npz", out_dir / "summary.json"
    for path in (deck, npz, summary_path):
        if not path.is_file():
            raise InputError("not found; export the model with analysis.boundary: periodic", file=path)
    info = json.loads(summary_path.read_text()).get("periodic")
    if not info:
        raise InputError("summary.json has no 'periodic' section; export with analysis.boundary: periodic", file=summary_path)
    text = set_solver(deck.read_text(), solver)
    exe = shutil.which(ccx)
    if exe is None:
        raise EngineError(f"CalculiX executable {ccx!r} not found; install the Debian package calculix-ccx")
    start = time.perf_counter()
    parts = processes or (2 if (os.cpu_count() or 1) >= 2 else 1)
    decks = _split_deck(text, parts)
    at_a_time = min(concurrent or len(decks), len(decks))
    per_run = threads or max(1, (os.cpu_count() or 1) // at_a_time)
    texts, log, usage = _run_ccx(exe, decks, timeout, at_a_time, per_run)
    solve_seconds = time.perf_counter() - start
    (out_dir / PERIODIC_DECK.replace(".inp", ".log")).write_text(log)
    with np.load(io.BytesIO(npz.read_bytes())) as f:
        data = {k: f[k] for k in f.files}
    steps = [step for t in texts for step in parse_periodic_dat(t)]
    result = stiffness_result(steps, data, info)
    result["seconds"] = round(time.perf_counter() - start, 3)
    result["solve_seconds"] = round(solve_seconds, 3)
    result["ccx_cpu_seconds"] = round(usage["cpu_seconds"], 3)
    result["ccx_peak_rss_mb"] = [round(b / 2**20, 1) for b in usage["peak_rss"]]
    result["solver"] = sorted(set(re.findall(r"^\*Static, solver=(.*)$", text, re.M | re.I)))
    result["processes"] = len(texts)
    result["concurrent"] = at_a_time
    result["threads"] = per_run
    result["ccx_warnings"] = log.count("*WARNING")
    (out_dir / "homogenised.json").write_text(json.dumps(result, indent=2, sort_keys=True))
    return result
