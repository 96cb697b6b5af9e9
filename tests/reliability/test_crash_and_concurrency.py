"""Crash safety and concurrency of the store with the real pipeline (CLI in subprocesses)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import wovenflow
from wovenflow.runtime.store import ArtifactStore

ROOT = Path(__file__).resolve().parents[2]
PLAIN = ROOT / "workflows" / "plain_weave.yaml"
FAST = ["matrix.edge_length=0.5", "matrix.epsilon=0.002", "tows.fiber_element_size=0.4", "tows.perimeter_seeds=16"]


def _cli(store: Path, out: Path, *extra: str) -> list[str]:
    sets = [a for s in FAST for a in ("--set", s)]
    return [sys.executable, "-m", "wovenflow", "--quiet", "run", str(PLAIN), "--store", str(store), "--out", str(out),
            "--json", *sets, *extra]


#: fTetWild is not deterministic (measured: three calls on one input gave 6273, 6236 and 6281 tets, even with
#: num_threads=1), so the matrix and what is built from it are compared by key, not by content.
FROM_TETWILD = {"matrix", "assembly", "export"}


def _digests(store: ArtifactStore) -> dict[tuple[str, str], dict[str, str]]:
    """Output digests by (stage, key); stages built on TetWild keep only their key."""
    return {(s, k): {} if s in FROM_TETWILD else store.manifest(s, k)["outputs"] for s, k in store.entries()}


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, ArtifactStore]:
    store_dir = tmp_path_factory.mktemp("ref-store")
    record = wovenflow.run(PLAIN, store=store_dir, out=tmp_path_factory.mktemp("ref-out"), scheduler="sync", overrides=FAST)
    return record, ArtifactStore(store_dir)


def test_distributed_cluster_gives_identical_keys_and_digests(reference, tmp_path: Path) -> None:
    _, ref_store = reference
    store_dir = tmp_path / "store"
    other = wovenflow.run(PLAIN, store=store_dir, out=tmp_path / "out", scheduler="distributed", workers=2, overrides=FAST)
    assert other["status"] == "ok"
    assert _digests(ArtifactStore(store_dir)) == _digests(ref_store)


def test_kill_minus_nine_never_exposes_a_partial_artifact(reference, tmp_path: Path) -> None:
    _, ref_store = reference
    store_dir = tmp_path / "store"
    rng_delays = [1.5, 3.0, 5.0, 8.0]
    for delay in rng_delays:
        proc = subprocess.Popen(_cli(store_dir, tmp_path / "out", "--scheduler", "processes"), cwd=ROOT,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        time.sleep(delay)
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=60)
        store = ArtifactStore(store_dir)
        for stage, key in store.entries():
            assert store.verify(stage, key) == [], f"{stage}/{key} is not sound after kill -9 at {delay} s"
    done = subprocess.run(_cli(store_dir, tmp_path / "out", "--scheduler", "sync"), cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    record = json.loads(done.stdout.strip().splitlines()[-1])
    assert record["status"] == "ok"
    assert _digests(ArtifactStore(store_dir)) == _digests(ref_store)
    verify = subprocess.run([sys.executable, "-m", "wovenflow", "cache", "verify", "--store", str(store_dir)],
                            cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert verify.returncode == 0, verify.stdout


def test_two_runs_at_once_both_finish_and_commit_each_artifact_once(reference, tmp_path: Path) -> None:
    _, ref_store = reference
    store_dir = tmp_path / "store"
    procs = [
        subprocess.Popen(_cli(store_dir, tmp_path / f"out{i}", "--scheduler", "threads"), cwd=ROOT,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for i in range(2)
    ]
    records = []
    for proc in procs:
        out, err = proc.communicate(timeout=900)
        assert proc.returncode == 0, err
        records.append(json.loads(out.strip().splitlines()[-1]))
    assert all(r["status"] == "ok" for r in records)
    store = ArtifactStore(store_dir)
    assert _digests(store) == _digests(ref_store)
    computed = [sum(c["computed"] for c in r["stages"].values()) for r in records]
    assert sum(computed) == len(_digests(store)), "every artifact is committed exactly once across the two runs"
