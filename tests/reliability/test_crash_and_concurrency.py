"""Crash safety and concurrency of the store with the real pipeline (CLI in subprocesses)."""

from __future__ import annotations

import json
import os
import shutil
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
FAST = ["matrix.edge_length=0.8", "matrix.epsilon=0.005", "tows.fiber_element_size=0.4", "tows.perimeter_seeds=16"]


def _cli(store: Path, out: Path, *extra: str) -> list[str]:
    sets = [a for s in FAST for a in ("--set", s)]
    return [sys.executable, "-m", "wovenflow", "--quiet", "run", str(PLAIN), "--store", str(store), "--out", str(out),
            "--json", *sets, *extra]


#: fTetWild is not deterministic (measured: three calls on one input gave 6273, 6236 and 6281 tets, even with
#: num_threads=1). Keys are built from upstream *contents*, so the matrix key is reproducible but its content
#: is not, and the keys of assembly and export (built from the matrix content) change with it.
FROM_TETWILD = {"matrix", "assembly", "export"}


def _digests(store: ArtifactStore) -> dict[tuple[str, str], dict[str, str]]:
    """Output digests by (stage, key) of the deterministic stages, the matrix by key only, and one entry
    per stage (no key) for assembly and export, which must exist exactly once and be sound."""
    out: dict[tuple[str, str], dict[str, str]] = {}
    for stage, key in store.entries():
        assert store.verify(stage, key) == [], f"{stage}/{key} is not sound"
        if stage in ("assembly", "export"):
            assert (stage, "") not in out, f"two {stage} entries"
            out[(stage, "")] = {}
        else:
            out[(stage, key)] = {} if stage in FROM_TETWILD else store.manifest(stage, key)["outputs"]
    return out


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
    rng_delays = [1.5, 3.5, 6.0]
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
    assert sum(computed) == len(list(store.entries())), "every artifact is committed exactly once across the two runs"
    for r in records:  # every node counted once per run: computed, or cached (found, or a lost race)
        assert sum(c["computed"] + c["cached"] for c in r["stages"].values()) == len(list(store.entries())), r["stages"]
        assert r["lost_races"] <= sum(c["cached"] for c in r["stages"].values())


def test_corrupt_chunk_and_deleted_file_are_reported_and_only_they_recompute(reference, tmp_path: Path) -> None:
    _, ref_store = reference
    store_dir = tmp_path / "store"
    shutil.copytree(ref_store.root, store_dir)
    store = ArtifactStore(store_dir)
    by_stage: dict[str, list[str]] = {}
    for stage, key in store.entries():
        by_stage.setdefault(stage, []).append(key)
    flipped = ("tow_mesh", sorted(by_stage["tow_mesh"])[0])
    deleted = ("touch", sorted(by_stage["touch"])[-1])
    chunk = max((p for p in Path(store.entry_path(*flipped)).rglob("*") if p.is_file() and p.name != "zarr.json"),
                key=lambda p: p.stat().st_size)
    data = bytearray(chunk.read_bytes())
    data[len(data) // 3] ^= 0x5A
    chunk.write_bytes(bytes(data))
    next(p for p in Path(store.entry_path(*deleted)).rglob("*") if p.is_file() and p.name != "zarr.json").unlink()
    verify = subprocess.run([sys.executable, "-m", "wovenflow", "cache", "verify", "--store", str(store_dir)],
                            cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert verify.returncode == 1
    assert f"BAD tow_mesh/{flipped[1]}" in verify.stdout and f"BAD touch/{deleted[1]}" in verify.stdout
    assert "2 bad" in verify.stdout
    record = wovenflow.run(PLAIN, store=store_dir, out=tmp_path / "out", scheduler="sync", overrides=FAST)
    assert record["status"] == "ok"
    computed = {stage: c["computed"] for stage, c in record["stages"].items() if c["computed"]}
    assert computed == {"tow_mesh": 1, "touch": 1}, "only the two damaged artifacts (same content: early cutoff)"
    assert _digests(ArtifactStore(store_dir)) == _digests(ref_store)


def test_disk_full_during_a_commit_is_reported_and_leaves_no_partial_entry(tmp_path: Path, monkeypatch, capsys) -> None:
    import errno

    import zarr.storage

    from wovenflow.cli.main import main as cli_main

    real_set = zarr.storage.LocalStore.set
    calls = {"n": 0}

    async def full(self, key, value):
        calls["n"] += 1
        if calls["n"] >= 6:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return await real_set(self, key, value)

    monkeypatch.setattr(zarr.storage.LocalStore, "set", full)
    store_dir = tmp_path / "store"
    code = cli_main(["--quiet", "validate", str(PLAIN), "--store", str(store_dir)])
    err = capsys.readouterr().err.strip()
    assert code == 1
    assert len(err.splitlines()) == 1 and "No space left on device" in err and "cannot commit" in err, err
    store = ArtifactStore(store_dir)
    assert os.listdir(store_dir / "tmp") == []
    assert all(store.verify(s, k) == [] for s, k in store.entries())
    monkeypatch.setattr(zarr.storage.LocalStore, "set", real_set)
    assert cli_main(["--quiet", "validate", str(PLAIN), "--store", str(store_dir)]) == 0
