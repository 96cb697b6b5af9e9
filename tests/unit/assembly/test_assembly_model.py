import dataclasses

import numpy as np
import pytest
from synthetic_case import box_case

from wovenflow.assembly import assemble
from wovenflow.assembly.cohesive import cohesive_patch
from wovenflow.data import decode, encode
from wovenflow.data.elements import HEX8_FACES, TET4_FACES
from wovenflow.data.model import PART_COHESIVE, PART_MATRIX, PART_TOW, AssembledModel
from wovenflow.errors import GeometryError, InputError


def interior_skin_faces(case):
    tows, _, _, domain = case
    lo, hi = domain.box
    count = 0
    for tow in tows:
        quads = tow.nodes[np.take_along_axis(tow.hexahedra[tow.skin_element], HEX8_FACES[tow.skin_face], axis=1)]
        on = np.zeros(len(quads), bool)
        for axis in range(3):
            for plane in (lo[axis], hi[axis]):
                on |= np.all(np.isclose(quads[:, :, axis], plane), axis=1)
        count += int((~on).sum())
    return count


@pytest.mark.parametrize("fixture", ["single", "two"])
def test_cohesive_count_equals_interior_skin_faces(fixture, request):
    case = request.getfixturevalue(f"{fixture}_case")
    model = request.getfixturevalue(f"{fixture}_model")
    assert len(model.coh8) == interior_skin_faces(case)
    assert len(model.coh6) == 0
    # single tow: lateral faces only (4 sides x 4 long x 3 wide), end caps are on the domain boundary
    if fixture == "single":
        assert len(model.coh8) == 48
        assert model.report["skin_faces_on_boundary"] == 18


def test_cohesive_bottom_on_skin_top_on_outer_nodes(two_model, two_case):
    model = two_model
    tows = two_case[0]
    for tow_index, tow in enumerate(tows):
        sel = model.coh8_tow == tow_index
        bottom = model.coh8[sel, :4]
        top = model.coh8[sel, 4:]
        assert np.all(model.node_part[bottom] == PART_TOW)
        assert np.all(model.node_tow[bottom] == tow_index)
        assert np.all(model.node_part[top] == PART_COHESIVE)
        # zero thickness: top nodes coincide with the bottom nodes they sit on
        np.testing.assert_allclose(model.nodes[top], model.nodes[bottom], atol=1e-12)
        # bottom faces are exactly skin faces of the tow, in skin (outward) order
        rows = model.coh8_skin_row[sel]
        offset = int(np.flatnonzero(model.node_tow == tow_index)[0])
        skin = np.take_along_axis(tow.hexahedra[tow.skin_element[rows]], HEX8_FACES[tow.skin_face[rows]], axis=1)
        np.testing.assert_array_equal(bottom, skin + offset)
        # thickness direction 0->4 is outward: bottom-face normal points away from the tow centroid
        p = model.nodes[bottom]
        normal = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        outward = p.mean(axis=1) - tow.nodes.mean(axis=0)
        assert np.all(np.einsum("ij,ij->i", normal, outward) > 0)


@pytest.mark.parametrize("ccx", [False, True])
def test_every_node_slave_at_most_once_and_no_bc_on_slaves(two_model, ccx):
    ties = two_model.ties(ccx=ccx)
    slaves = np.concatenate([t[2] for t in ties])
    assert len(slaves) == len(np.unique(slaves))
    fixed = two_model.ccx_fixed_nodes if ccx else two_model.fixed_nodes
    loaded = two_model.ccx_loaded_nodes if ccx else two_model.loaded_nodes
    pins = two_model.ccx_pin_nodes if ccx else two_model.pin_nodes
    assert not np.isin(slaves, np.concatenate([fixed, loaded, pins])).any()


def test_outer_nodes_are_slaves_of_exactly_one_tie(two_model):
    outer = np.flatnonzero(two_model.node_part == PART_COHESIVE)
    slaves = np.concatenate([t[2] for t in two_model.ties()])
    np.testing.assert_array_equal(np.sort(slaves), outer)
    # one tie per patch: 2 tow/matrix + 2 tow/tow (each tow has its own layer)
    pairs = sorted((t[0], t[1]) for t in two_model.ties())
    assert pairs == [(0, -1), (0, 1), (1, -1), (1, 0)]


def _master_points(model, elements, faces):
    off = model.block_offsets
    pts = []
    for e, f in zip(elements.tolist(), faces.tolist(), strict=True):
        if e < off["hexahedra"]:
            pts.append(model.nodes[model.tets[e][TET4_FACES[f]]])
        else:
            pts.append(model.nodes[model.hexahedra[e - off["hexahedra"]][HEX8_FACES[f]]])
    return np.concatenate(pts)


def test_tie_masters_touch_their_slaves(two_model):
    """Each slave node lies on a master face corner location (conforming synthetic meshes)."""
    for _, partner, slaves, elements, faces in two_model.ties():
        master = _master_points(two_model, elements, faces)
        d = np.linalg.norm(two_model.nodes[slaves][:, None] - master[None], axis=2).min(axis=1)
        assert d.max() < 1e-9
        off = two_model.block_offsets
        if partner < 0:
            assert np.all(elements < off["hexahedra"])  # matrix cavity faces
        else:
            assert np.all(two_model.hex_tow[elements - off["hexahedra"]] == partner)


def test_boundary_sets_on_their_planes(single_model):
    m = single_model
    assert np.allclose(m.nodes[m.fixed_nodes, 0], 0.0)
    assert np.allclose(m.nodes[m.loaded_nodes, 0], 4.0)
    # every matrix and tow node on x = 0 except tie slaves is fixed
    on = np.flatnonzero(np.isclose(m.nodes[:, 0], 0.0) & (m.node_part != PART_COHESIVE))
    assert np.isin(on, m.fixed_nodes).all()
    assert m.settings["load"]["area"] == pytest.approx(25.0)
    assert m.settings["load"]["length"] == pytest.approx(4.0)


def test_node_blocks_and_orientations(single_model, single_case):
    m = single_model
    tows, _, matrix, _ = single_case
    assert int((m.node_part == PART_MATRIX).sum()) == len(matrix.nodes)
    assert int((m.node_part == PART_TOW).sum()) == len(tows[0].nodes)
    np.testing.assert_allclose(m.orientations, tows[0].orientations)
    assert m.element_count == len(matrix.tets) + len(tows[0].hexahedra) + len(m.coh8)


def test_payload_round_trip(two_model):
    arrays, attrs = encode(two_model)
    back = decode(arrays, attrs)
    assert isinstance(back, AssembledModel)
    for f in dataclasses.fields(AssembledModel):
        a, b = getattr(two_model, f.name), getattr(back, f.name)
        if isinstance(a, np.ndarray):
            np.testing.assert_array_equal(a, b)
        else:
            assert a == b


def test_thick_layer_moves_outer_nodes_outward():
    points = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    quad = np.array([[0, 1, 2, 3]])
    patch = cohesive_patch(points, quad, np.zeros((0, 3), np.int64), np.array([0]), np.zeros(0, np.int64), 4, 0.1)
    np.testing.assert_allclose(patch.outer_points - points, np.tile([0, 0, 0.1], (4, 1)))
    np.testing.assert_array_equal(patch.coh8, [[0, 1, 2, 3, 4, 5, 6, 7]])


def test_errors(single_case, params):
    tows, touches, matrix, domain = single_case
    with pytest.raises(InputError, match="not unique"):
        assemble([tows[0], tows[0]], touches, matrix, domain, params)
    with pytest.raises(InputError, match="no touch"):
        assemble(tows, [], matrix, domain, params)
    bad = {**params, "analysis": {**params["analysis"], "fixed_side": "y-"}}
    with pytest.raises(InputError, match="side"):
        assemble(tows, touches, matrix, domain, bad)
    empty = dataclasses.replace(matrix, cavity_element=np.zeros(0, np.int64), cavity_face=np.zeros(0, np.int64),
                                cavity_offsets=np.zeros(2, np.int64))
    with pytest.raises(GeometryError, match="empty"):
        assemble(tows, touches, empty, domain, params)
    renamed = dataclasses.replace(matrix, cavity_tows=("other",))
    with pytest.raises(GeometryError, match="no cavity"):
        assemble(tows, touches, renamed, domain, params)


def test_clamped_mode_has_no_pins(single_case, params):
    clamped = {**params, "analysis": {**params["analysis"], "constraint": "clamped"}}
    model = assemble(*single_case, clamped)
    assert model.pin_nodes.tolist() == [-1, -1]
    assert box_case()[0][0].name == model.tow_names[0]


def test_wedge_tow_ending_inside_gets_coh3d6_end_caps(params):
    case = box_case((6, 5, 5), 1.0, (("tow_a", (1, 4), (1, 4), (1, 0, 0)),), x_range=(1, 5), wedges=True)
    tow = case[0][0]
    quads, tris = tow.skin_polygons()
    model = assemble(*case, params)
    assert len(model.coh6) == len(tris) == 2 * 2 * 9  # two wedges per cube, both end caps inside
    assert len(model.coh8) == len(quads) == 4 * 4 * 3
    assert model.report["skin_faces_on_boundary"] == 0
    np.testing.assert_allclose(model.nodes[model.coh6[:, 3:]], model.nodes[model.coh6[:, :3]])
    # 1->4 edge along the fiber here, not along axis 3: flagged for CompDam
    assert any("C3D6" in w for w in model.report["warnings"])
    # the cavity covers the end caps too: one tie, all outer nodes slaves
    (_, partner, slaves, _, _), = model.ties()
    assert partner == -1 and len(slaves) == int((model.node_part == PART_COHESIVE).sum())
