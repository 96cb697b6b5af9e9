import os
import subprocess
import sys

import numpy as np
import pytest

from wovenflow.runtime.keys import array_digest, canonical_json, node_key

RECIPE = {
    "stage": "tow_mesh",
    "version": 3,
    "source": "0" * 64,
    "engines": {"numpy": "2.0.0", "trimesh": "4.0.0"},
    "params": {"perimeter_seeds": 40, "through_thickness": 2, "roles": {"b", "a"}, "size": 0.2},
    "inputs": {"surface": ["a" * 64]},
    "files": {"tow": "b" * 64},
}
# Committed golden key: changes only when the key recipe changes on purpose (then bump KEY_SALT).
GOLDEN_KEY = "9e12242854500222b815b520c6e2a754a4f769d20e675efc5a2523ed9ab3abe9"


def _key() -> str:
    return node_key(**RECIPE)


def test_golden_key_is_stable() -> None:
    assert _key() == GOLDEN_KEY


@pytest.mark.heavy
@pytest.mark.parametrize("seed", ["0", "1", "12345"])
def test_same_key_in_another_process_with_other_hash_seed(seed: str) -> None:
    code = (
        "from tests.unit.runtime.test_keys import _key; print(_key())"
    )
    env = {**os.environ, "PYTHONHASHSEED": seed}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True,
                         cwd=os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(__file__)))))
    assert out.stdout.strip() == _key()


def test_c_and_fortran_order_give_the_same_digest() -> None:
    a = np.arange(24, dtype=np.float64).reshape(4, 6)
    assert array_digest(a) == array_digest(np.asfortranarray(a))
    assert array_digest(a) == array_digest(a.astype(">f8"))
    assert array_digest(a) != array_digest(a.T)  # same bytes in F order, other shape
    assert array_digest(a) != array_digest(a.astype(np.float32))


@pytest.mark.parametrize("array", [
    np.zeros((0, 3)), np.zeros((5, 0, 2), dtype=np.int32), np.ones(7, dtype=bool), np.array(3.0),
    np.arange(30, dtype=">i8").reshape(5, 6)[::2, 1::2], np.zeros((2, 3), dtype="<U3"),
], ids=lambda a: f"{a.dtype}{a.shape}")
def test_the_digest_hashes_the_bytes_of_the_canonical_array_without_a_copy(array: np.ndarray) -> None:
    """Stores written before keep their keys: the digest is that of the C-order little-endian bytes."""
    import hashlib

    little = np.ascontiguousarray(array, dtype=array.dtype.newbyteorder("<"))
    h = hashlib.blake2b(digest_size=32)
    h.update(f"{little.dtype.str}|{list(array.shape)}|".encode())
    h.update(little.tobytes(order="C"))
    assert array_digest(array) == h.hexdigest()


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_non_finite_numbers_are_rejected(bad: float) -> None:
    with pytest.raises(ValueError, match="non-finite"):
        canonical_json({"a": [1, {"b": bad}]})


def test_whole_floats_key_like_ints_and_sets_are_sorted() -> None:
    assert canonical_json({"a": 1.0}) == canonical_json({"a": 1})
    assert canonical_json({"s": {"x", "y", "z"}}) == canonical_json({"s": ["x", "y", "z"]})


@pytest.mark.parametrize(
    "change",
    [
        {"version": 4},
        {"params": {**RECIPE["params"], "perimeter_seeds": 44}},
        {"inputs": {"surface": ["c" * 64]}},
        {"source": "1" * 64},
        {"engines": {"numpy": "2.0.1", "trimesh": "4.0.0"}},
        {"files": {"tow": "d" * 64}},
    ],
)
def test_a_changed_part_changes_the_key(change: dict) -> None:
    assert node_key(**{**RECIPE, **change}) != _key()


def test_key_ignores_mapping_order() -> None:
    reordered = {**RECIPE, "params": dict(reversed(list(RECIPE["params"].items())))}
    assert node_key(**reordered) == _key()
