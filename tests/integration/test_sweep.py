"""``sweep``: variants share the store; with the processes scheduler two variants run at once."""

from __future__ import annotations

from pathlib import Path

import wovenflow
from wovenflow.runtime.store import ArtifactStore

from .conftest import FAST, PLAIN


def test_two_variants_at_once_share_the_tow_stages_and_each_get_their_own_model(baseline: dict, session_store: Path,
                                                                              tmp_path: Path) -> None:
    base = [o for o in FAST if not o.startswith("matrix.edge_length")]
    # edge lengths no other test uses, so each variant builds its own matrix
    records = wovenflow.sweep(PLAIN, {"matrix.edge_length": ["0.53", "0.57"]}, store=session_store, out=tmp_path,
                              scheduler="processes", workers=2, overrides=base, parallel=2)
    assert [r["variant"] for r in records] == [{"matrix.edge_length": "0.53"}, {"matrix.edge_length": "0.57"}]
    for record in records:
        assert record["status"] == "ok"
        stages = record["stages"]
        # only the matrix and what is built on it differ between the variants and the baseline
        assert {s for s, c in stages.items() if c["computed"]} == {"matrix", "assembly", "export"}
        assert all(c["computed"] == 1 for s, c in stages.items() if c["computed"])
        assert (Path(record["out_dir"]) / "model.inp").is_file()
        assert (Path(record["out_dir"]) / "report.json").is_file()
    first, second = (Path(r["out_dir"]) / "model.inp" for r in records)
    assert first.parent != second.parent and first.read_bytes() != second.read_bytes()
    store = ArtifactStore(session_store)
    logs = [store.run_log(r["run_id"]) for r in records]
    matrix_keys = [{e["key"] for e in log if e["stage"] == "matrix" and e["event"] == "computed"} for log in logs]
    assert len(matrix_keys[0] | matrix_keys[1]) == 2
