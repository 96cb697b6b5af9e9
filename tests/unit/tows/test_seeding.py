"""Quadrant seeding: start on +axis 2, counter-clockwise, quadrant ends on the axes, uniform spacing."""

from __future__ import annotations

import numpy as np
import pytest

from wovenflow.errors import GeometryError
from wovenflow.tows.seeding import seed_profile


def ellipse_loop(a: float, b: float, n: int = 720, phase: float = 0.3) -> np.ndarray:
    t = phase + 2 * np.pi * np.arange(n) / n
    return np.stack([np.zeros(n), a * np.cos(t), b * np.sin(t)], axis=1)


@pytest.mark.parametrize("reverse", [False, True])
def test_seeds_start_on_axis_2_and_run_counter_clockwise(reverse):
    loop = ellipse_loop(1.0, 0.2)
    if reverse:
        loop = loop[::-1]
    seeds = seed_profile(loop, np.zeros(3), np.eye(3), 40, "t", "profile 3")
    uv = seeds[:, 1:]
    assert uv[0] == pytest.approx([1.0, 0.0], abs=2e-5)
    assert uv[10] == pytest.approx([0.0, 0.2], abs=2e-5)
    assert uv[20] == pytest.approx([-1.0, 0.0], abs=2e-5)
    assert uv[30] == pytest.approx([0.0, -0.2], abs=2e-5)
    ang = np.unwrap(np.arctan2(uv[:, 1] / 0.2, uv[:, 0]))
    assert np.all(np.diff(ang) > 0)
    # uniform in each quadrant (up to the chord-vs-arc difference)
    step = np.linalg.norm(np.diff(np.concatenate([uv, uv[:1]]), axis=0), axis=1)
    for q in range(4):
        s = step[10 * q : 10 * q + 10]
        assert s.max() / s.min() < 1.05


def test_seeds_lie_on_the_loop():
    loop = ellipse_loop(0.8, 0.3, n=64)
    seeds = seed_profile(loop, np.zeros(3), np.eye(3), 40, "t", "p")
    a, b = loop[:, 1:], np.roll(loop[:, 1:], -1, axis=0)
    for s in seeds[:, 1:]:
        t = np.clip(np.einsum("ij,ij->i", s - a, b - a) / np.einsum("ij,ij->i", b - a, b - a), 0, 1)
        assert np.linalg.norm(a + t[:, None] * (b - a) - s, axis=1).min() < 1e-12


def test_centroid_outside_the_profile_is_a_geometry_error():
    # a C-shaped profile: the +u half axis from its centroid misses it
    t = np.linspace(0.4, 2 * np.pi - 0.4, 200)
    outer = np.stack([np.cos(t), np.sin(t)], axis=1)
    inner = 0.8 * outer[::-1]
    uv = np.concatenate([outer, inner])
    loop = np.concatenate([np.zeros((len(uv), 1)), uv], axis=1)
    centroid = np.array([0.0, -0.3, 0.0])
    with pytest.raises(GeometryError) as err:
        seed_profile(loop, centroid, np.eye(3), 40, "warp_1", "profile 7")
    assert err.value.tow == "warp_1"
    assert err.value.where == "profile 7"
