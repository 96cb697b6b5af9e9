"""``wovenflow homogenise --solver / --processes / --concurrent``: the direct and iterative CalculiX solvers
give the same effective stiffness, and the runs report their peak memory (issue 22, paper cell).

Stated bound: SPOOLES and ITERATIVE CHOLESKY agree within 0.5 % on every entry of C (relative to the largest
diagonal term) on the straight-tow cell with non-matching + faces (tows, ties and periodic equations).
"""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from periodic_case import STRAIGHT_TOW, cell, jitter_plus_faces, periodic_params

from wovenflow.cli.main import main
from wovenflow.errors import InputError
from wovenflow.export.ccx_periodic import PERIODIC_DECK
from wovenflow.export.files import export_files
from wovenflow.export.homogenise import SOLVERS, homogenise, set_solver


def write_cell(out_dir: Path) -> Path:
    model = jitter_plus_faces(cell((2, 8, 8), 0.5, STRAIGHT_TOW), 0.1)
    for name, data in export_files(model, periodic_params()).items():
        (out_dir / name).parent.mkdir(parents=True, exist_ok=True)
        (out_dir / name).write_bytes(data)
    return out_dir


def test_set_solver_rewrites_every_static_card():
    deck = "*Heading\n*Step\n*Static, solver=SPOOLES\n*End Step\n*Step\n*STATIC, SOLVER=SPOOLES\n*End Step\n"
    out = set_solver(deck, "iterative")
    assert out.count("*Static, solver=ITERATIVE CHOLESKY") == 2 and "SPOOLES" not in out
    assert set_solver(deck, "Scaling").count("ITERATIVE SCALING") == 2
    assert set_solver(deck, None) == deck
    with pytest.raises(InputError, match="unknown CalculiX solver 'pardiso'"):
        set_solver(deck, "pardiso")
    with pytest.raises(InputError, match="no"):
        set_solver("*Heading\n", "spooles")
    assert set(SOLVERS.values()) == {"SPOOLES", "ITERATIVE CHOLESKY", "ITERATIVE SCALING"}


@pytest.mark.ccx
def test_direct_and_iterative_solvers_agree(tmp_path):
    direct_dir, iterative_dir = write_cell(tmp_path / "direct"), write_cell(tmp_path / "iterative")
    direct = homogenise(direct_dir, solver="spooles")
    # one run of six cases at a time: what bounds the memory of a big cell
    iterative = homogenise(iterative_dir, solver="iterative", processes=2, concurrent=1)
    assert direct["solver"] == ["SPOOLES"] and iterative["solver"] == ["ITERATIVE CHOLESKY"]
    assert iterative["processes"] == 2 and iterative["concurrent"] == 1
    assert direct["threads"] == 1  # two concurrent runs share the cores
    assert "solver=ITERATIVE CHOLESKY" not in (direct_dir / PERIODIC_DECK).read_text()  # the deck is left as written
    a, b = np.array(direct["stiffness"]), np.array(iterative["stiffness"])
    assert np.abs(a - b).max() / np.abs(np.diag(a)).max() < 0.005
    for key, value in direct["engineering"].items():
        assert iterative["engineering"][key] == pytest.approx(value, rel=0.005), key
    for r in (direct, iterative):
        assert len(r["ccx_peak_rss_mb"]) == r["processes"] and min(r["ccx_peak_rss_mb"]) > 1.0
        assert r["ccx_cpu_seconds"] > 0


@pytest.mark.ccx
def test_cli_solver_option(tmp_path, capsys):
    out_dir = write_cell(tmp_path)
    assert main(["homogenise", str(out_dir), "--solver", "scaling", "--processes", "1", "--json"]) == 0
    r = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert r["solver"] == ["ITERATIVE SCALING"] and r["processes"] == 1
    assert r["positive_definite"] and r["symmetry_error"] < 0.01
    assert main(["homogenise", str(out_dir), "--concurrent", "0"]) == 2
    assert main(["homogenise", str(out_dir), "--timeout", "0"]) == 2


@pytest.mark.ccx
def test_threads_of_a_lone_run_leave_the_stiffness(tmp_path, capsys):
    """One ccx run at a time gets the cores as OpenMP threads; its stiffness is the one-thread result to
    rounding (ccx threads the element matrices, whose sums may come in another order)."""
    out_dir = write_cell(tmp_path)
    one = homogenise(out_dir, processes=1, threads=1)
    two = homogenise(out_dir, processes=1, threads=2)
    assert one["threads"] == 1 and two["threads"] == 2 and two["concurrent"] == 1
    a, b = np.array(one["stiffness"]), np.array(two["stiffness"])
    assert np.abs(a - b).max() <= 1e-9 * np.abs(np.diag(a)).max()
    assert main(["homogenise", str(out_dir), "--processes", "1", "--threads", "2", "--timeout", "600", "--json"]) == 0
    r = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert r["threads"] == 2
