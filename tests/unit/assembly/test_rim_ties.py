"""Rim of a closed touch patch: every cohesive slave is tied to the surface it faces (assembly/rims.py).

The case: two box tows side by side, touching on the plane y = 3 with no matrix between them (a closed
gap). Along the top row of the shared plane tow b parts from tow a: its top edge nodes are moved 0.04 away
(beyond the critical distance 0.03, well within the tie tolerance 0.5). The paper's touch rule (a face is
touching when 3+ of its nodes lie within the critical distance of the partner) then leaves the top-row faces
of both tows on the shared plane facing the matrix, which is not there: their lower nodes lie a whole
element (1.0) from the cavity, 0 from the partner. Tied to the cavity (the old assembly), those slaves are
beyond the tolerance, i.e. left untied by the solver.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from synthetic_case import box_case, default_params, hex_face_nodes

import wovenflow.assembly.model as model_module
from wovenflow.assembly import assemble
from wovenflow.assembly.rims import tie_tolerance
from wovenflow.data import TowTouch
from wovenflow.engines.winding import point_mesh_distances
from wovenflow.export import export_files
from wovenflow.export.explicit import tow_thickness
from wovenflow.export.reader import elements, read_keywords, sets
from wovenflow.export.tie_gaps import position_tolerance
from wovenflow.testing.tie_reach import slave_reach, surface_gaps, tie_reach

DC = 0.03  # critical distance
PART = 0.04  # how far tow b's top edge parts from tow a
SHAPE = (3, 6, 5)
TOWS = (("tow_a", (1, 3), (1, 4), (1, 0, 0)), ("tow_b", (3, 5), (1, 4), (1, 0, 0)))


def touch_rule(tows) -> list[TowTouch]:
    """The paper's touch classification: skin faces with 3+ nodes within DC of the other tow's skin."""
    out = []
    for i, mesh in enumerate(tows):
        other = tows[1 - i]
        quads = hex_face_nodes(other)
        tris = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
        faces = hex_face_nodes(mesh)
        near = point_mesh_distances(other.nodes, tris, mesh.nodes)[0] <= DC
        touching = near[faces].sum(axis=1) >= 3
        out.append(TowTouch(mesh.name, (other.name,), np.where(touching, 0, -1).astype(np.int64)))
    return out


def rim_case(part: float = PART):
    tows, _, matrix, domain = box_case(SHAPE, 1.0, TOWS)
    b = tows[1]
    top_edge = (np.abs(b.nodes[:, 1] - 3.0) < 1e-9) & (np.abs(b.nodes[:, 2] - 4.0) < 1e-9)
    nodes = b.nodes.copy()
    nodes[top_edge, 1] += part
    tows[1] = dataclasses.replace(b, nodes=nodes)
    return tows, touch_rule(tows), matrix, domain


@pytest.fixture(scope="module")
def model():
    return assemble(*rim_case(), default_params())


def tolerance(model) -> float:
    return position_tolerance(tow_thickness(model))


def test_the_case_has_rim_faces_the_touch_rule_leaves_facing_the_matrix():
    tows, touches, _, _ = rim_case()
    for mesh, touch in zip(tows, touches, strict=True):
        centroids = mesh.nodes[hex_face_nodes(mesh)].mean(axis=1)
        on_plane = np.abs(centroids[:, 1] - 3.0) < 0.1
        top_row = on_plane & (centroids[:, 2] > 3.0)
        assert np.all(touch.skin_partner[on_plane & ~top_row] == 0)
        assert np.count_nonzero(top_row) == SHAPE[0] and np.all(touch.skin_partner[top_row] == -1)


def test_every_cohesive_slave_lies_within_the_tolerance_of_its_master(model):
    tol = tolerance(model)
    assert tie_tolerance(model.nodes, model.hexahedra) == pytest.approx(tol, rel=1e-12)
    reach = tie_reach(model, tol)
    assert len(reach) == 4
    beyond = {(r.tow, r.partner): len(r.beyond(tol)) for r in reach}
    assert beyond == dict.fromkeys(beyond, 0)
    # the rim faces moved: one row of SHAPE[0] faces per tow, now tow/tow cohesive elements
    assert model.report["rim_faces"] == {"tow_a": SHAPE[0], "tow_b": SHAPE[0]}
    for tow in (0, 1):
        rows = model.coh8_tow == tow
        skin_nodes = model.nodes[model.coh8[rows & (model.coh8_partner == 1 - tow), :4]]
        on_plane = np.all(np.abs(skin_nodes[:, :, 1] - 3.0) <= PART + 1e-9, axis=1)
        assert np.count_nonzero(on_plane) == 3 * SHAPE[0]  # all three rows of the shared plane
        matrix_nodes = model.nodes[model.coh8[rows & (model.coh8_partner == -1), :4]]
        assert not np.any(np.all(np.abs(matrix_nodes[:, :, 1] - 3.0) <= PART + 1e-9, axis=1))


@pytest.mark.parametrize("part", [0.035, 0.2, 0.45, 0.7])
def test_a_rim_face_moves_only_when_the_partner_is_within_the_tolerance(part):
    model = assemble(*rim_case(part), default_params())
    tol = tolerance(model)
    beyond = {(r.tow, r.partner): len(r.beyond(tol)) for r in tie_reach(model, tol)}
    if part <= tol:  # every node of the rim faces within the tolerance of the partner: moved, all tied
        assert model.report["rim_faces"] == {"tow_a": SHAPE[0], "tow_b": SHAPE[0]}
        assert beyond == dict.fromkeys(beyond, 0)
    else:  # the upper nodes are too far from the partner: the face stays with the matrix (nothing ties it all)
        assert model.report["rim_faces"] == {}
        assert beyond[(0, -1)] == beyond[(1, -1)] == SHAPE[0] + 1


def old_assembly(monkeypatch):
    """The model the assembly built before rim faces moved: the skins' classification as given."""
    monkeypatch.setattr(model_module, "rim_skins", lambda skins, *args: (list(skins), {}))
    return assemble(*rim_case(), default_params())


def test_the_old_classification_leaves_rim_slaves_untied(monkeypatch):
    """Without the move (the classification as given), the same measure finds the rim slaves beyond it."""
    old = old_assembly(monkeypatch)
    tol = tolerance(old)
    beyond = {(r.tow, r.partner): r.beyond(tol) for r in tie_reach(old, tol)}
    # the lower nodes of the top-row rim faces, SHAPE[0] + 1 per tow, a whole element from the cavity
    assert {k: len(v) for k, v in beyond.items()} == {(0, -1): SHAPE[0] + 1, (0, 1): 0, (1, -1): SHAPE[0] + 1, (1, 0): 0}
    np.testing.assert_allclose(old.nodes[beyond[(0, -1)], 2], 3.0)


def test_no_node_is_a_slave_twice_and_the_ccx_ties_are_unchanged(model, monkeypatch):
    for ccx in (False, True):
        slaves = np.concatenate([t[2] for t in model.ties(ccx=ccx)])
        assert len(slaves) == len(np.unique(slaves))
    # every outer cohesive node is a slave of exactly one tie
    outer = np.unique(np.concatenate([model.coh8[:, 4:].ravel(), model.coh6[:, 3:].ravel()]))
    np.testing.assert_array_equal(np.sort(np.concatenate([t[2] for t in model.ties()])), outer)
    old = old_assembly(monkeypatch)
    for new_tie, old_tie in zip(model.ties(ccx=True), old.ties(ccx=True), strict=True):
        for a, b in zip(new_tie[2:], old_tie[2:], strict=True):
            np.testing.assert_array_equal(a, b)


def test_the_deck_puts_the_rim_in_the_tow_tow_set_tied_to_the_partner(model):
    params = default_params()
    cards = read_keywords(export_files(model, params)["model.inp"].decode())
    ties = [c for c in cards if c.keyword == "TIE"]
    assert len(ties) == len(model.tie_tow) == 4
    nsets = sets(cards, "NSET")
    elsets = sets(cards, "ELSET")
    numbers, conn = elements(cards)["COH3D8"]
    tow_tow = np.isin(numbers, elsets["COH_TOW_TOW"])
    # the rim elements (skin nodes within PART of the shared plane, top row) are in the tow/tow set (half
    # strength and toughness: test_export_decks.test_tow_tow_layers_carry_half_strength_and_toughness)
    coords = model.nodes[conn[:, :4] - 1]
    rim = np.all(np.abs(coords[:, :, 1] - 3.0) <= PART + 1e-9, axis=1) & (coords[:, :, 2].max(axis=1) > 3.5)
    assert np.count_nonzero(rim) == 2 * SHAPE[0] and np.all(tow_tow[rim])
    # their outer nodes are slaves of a tow/tow tie
    tie_slaves = [nsets[f"TIE_{k + 1}_SLAVE"] for k in range(len(ties))]
    partner_of = {k: int(model.tie_partner[k]) for k in range(len(ties))}
    rim_outer = np.unique(conn[rim, 4:])
    owner = {int(n): k for k, s in enumerate(tie_slaves) for n in s}
    assert all(partner_of[owner[int(n)]] >= 0 for n in rim_outer)


def test_the_reach_measures_orthogonal_distance_and_ridges():
    tri = np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]])
    points = np.array([[0.25, 0.25, 0.3], [0.25, 0.25, -0.2], [1.0, 1.0, 0.0], [-0.1, 0.3, 0.05]])
    reach = slave_reach(points, tri, 1.0)
    np.testing.assert_allclose(reach[:2], [0.3, 0.2])
    assert np.isinf(reach[2:]).all()  # beyond an edge: it projects into no face
    gaps = surface_gaps(points, tri)
    np.testing.assert_allclose(gaps, [0.3, 0.2, np.sqrt(0.5), np.hypot(0.1, 0.05)])
