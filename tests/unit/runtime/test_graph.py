from pathlib import Path

import pytest

from wovenflow.graphspec import NodeRequest
from wovenflow.runtime.execute import FAILED
from wovenflow.runtime.graph import plan_nodes
from wovenflow.runtime.progress import snapshot
from wovenflow.runtime.schedulers import build_graph, open_scheduler, run_plan
from wovenflow.runtime.store import ArtifactStore
from wovenflow.testing.toystage import TOY_STAGE


def _requests(scale_b: float = 2.0, fail_b: bool = False) -> list[NodeRequest]:
    return [
        NodeRequest(TOY_STAGE, "a", {"n": 4, "scale": 1.0}, tow="a"),
        NodeRequest(TOY_STAGE, "b", {"n": 4, "scale": scale_b, "fail": fail_b}, tow="b"),
        NodeRequest(TOY_STAGE, "a2", {"n": 4, "scale": 3.0}, {"up": ("a",)}, tow="a"),
        NodeRequest(TOY_STAGE, "b2", {"n": 4, "scale": 3.0}, {"up": ("b",)}, tow="b"),
        NodeRequest(TOY_STAGE, "total", {"n": 4, "scale": 0.5}, {"up": ("a2", "b2")}),
    ]


def _run(store: ArtifactStore, requests, scheduler="sync", keep_going=False, run_id="r1"):
    plan = plan_nodes(requests, store)
    with open_scheduler(scheduler, 2) as get:
        results = run_plan(plan, store, run_id, get, {"keep_going": keep_going})
    return plan, results


def test_second_run_computes_nothing(tmp_path: Path) -> None:
    store = ArtifactStore(tmp_path / "s")
    plan, results = _run(store, _requests())
    assert len(plan.to_run) == 5 and len(results) == 5
    plan2, results2 = _run(store, _requests(), run_id="r2")
    assert plan2.to_run == [] and results2 == {}
    assert build_graph(plan2, store, "r2", {}) == {}


def test_changing_one_branch_reruns_only_it_and_what_depends_on_it(tmp_path: Path) -> None:
    store = ArtifactStore(tmp_path / "s")
    first, _ = _run(store, _requests())
    plan = plan_nodes(_requests(scale_b=5.0), store, previous={n.label: (n.stage, n.key) for n in first.nodes})
    assert sorted(n.label for n in plan.to_run) == ["b", "b2", "total"]
    why = {n.label: n.why for n in plan.to_run}
    assert "params changed: scale" in why["b"]
    assert "inputs changed: up" in why["b2"]


@pytest.mark.parametrize("scheduler", ["threads", "processes"])
def test_schedulers_agree_with_sync(tmp_path: Path, scheduler: str) -> None:
    sync_store = ArtifactStore(tmp_path / "sync")
    other = ArtifactStore(tmp_path / scheduler)
    plan_a, _ = _run(sync_store, _requests())
    plan_b, _ = _run(other, _requests(), scheduler=scheduler)
    assert [n.key for n in plan_a.nodes] == [n.key for n in plan_b.nodes]
    for node in plan_a.nodes:
        assert sync_store.manifest(node.stage, node.key)["outputs"] == other.manifest(node.stage, node.key)["outputs"]


def test_keep_going_commits_the_other_branch_and_marks_dependents(tmp_path: Path) -> None:
    store = ArtifactStore(tmp_path / "s")
    plan, results = _run(store, _requests(fail_b=True), keep_going=True)
    by_label = plan.by_label
    assert store.has("toy", by_label["a2"].key)
    assert not store.has("toy", by_label["b"].key) and not store.has("toy", by_label["total"].key)
    assert results[by_label["b"].key][FAILED] == "b"
    assert results[by_label["total"].key][FAILED] == "b"
    events = store.run_events("r1")
    kinds = {(e["node"], e["event"]) for e in events}
    assert ("b", "failed") in kinds and ("total", "skipped") in kinds and ("b2", "skipped") in kinds
    counts = snapshot(plan, events)["toy"]
    assert counts == {"total": 5, "cached": 0, "done": 2, "running": 0, "failed": 3}
    # fixing b recomputes only what is missing
    plan2 = plan_nodes(_requests(), store)
    assert sorted(n.label for n in plan2.to_run) == ["b", "b2", "total"]


def test_failure_without_keep_going_raises_our_error(tmp_path: Path) -> None:
    from wovenflow.errors import GeometryError

    store = ArtifactStore(tmp_path / "s")
    with pytest.raises(GeometryError, match="asked to fail"):
        _run(store, _requests(fail_b=True), scheduler="processes")


def test_cycle_and_unknown_inputs_are_refused(tmp_path: Path) -> None:
    store = ArtifactStore(tmp_path / "s")
    with pytest.raises(ValueError, match="neither planned nor known"):
        plan_nodes([NodeRequest(TOY_STAGE, "x", {"n": 1, "scale": 1}, {"up": ("ghost",)})], store)
    with pytest.raises(ValueError, match="cycle"):
        plan_nodes([
            NodeRequest(TOY_STAGE, "x", {"n": 1, "scale": 1}, {"up": ("y",)}),
            NodeRequest(TOY_STAGE, "y", {"n": 1, "scale": 1}, {"up": ("x",)}),
        ], store)
