"""The matrix meshed block by block: each block on its own, then joined with tied interfaces.

Two crossing tows in a box split into 2 x 1 x 1 and 2 x 2 x 1 blocks (fTetWild once per block, a few
seconds each). The tests assert that the joined mesh keeps the one-piece volume, that every interface
is a pair of flat face sets on the shared plane covering the same area, that every tow has its whole
cavity, and that a block meshed without a tow that reaches into it is refused.
"""

import numpy as np
import pytest

from wovenflow.config.models import MatrixConfig
from wovenflow.data.boxes import block_boxes
from wovenflow.data.surfaces import DomainSurface
from wovenflow.errors import GeometryError
from wovenflow.matrix.blocks import block_matrix_mesh, interface_side, join_blocks
from wovenflow.matrix.build import matrix_mesh
from wovenflow.matrix.faces import BOX_SIDES, face_geometry
from wovenflow.matrix.skins import clip_to_domain, skin_surface, surface_volume
from wovenflow.matrix.tet10 import tet10_volumes
from wovenflow.testing.meshes import cylinder_tow_mesh

LO, HI = np.array([-1.0, -1.0, -0.5]), np.array([1.0, 1.0, 0.5])
BOX = DomainSurface.from_box(LO, HI)
PARAMS = {**MatrixConfig().model_dump(mode="json"), "close_gaps": False, "edge_length": 0.25, "epsilon": 1e-3, "box_margin": 0.05, "engine": "wildmesh", "optimize": True,
          "remesh": True, "tet_tows": False, "max_threads": 1}


def _tows():
    return [
        cylinder_tow_mesh(0.45, 0.2, 2.4, center=(0, -0.4, -0.2), n_around=16, n_radial=1, n_along=8, name="warp"),
        cylinder_tow_mesh(0.45, 0.2, 2.4, axis=(0, 1, 0), center=(0.3, 0, 0.2), n_around=16, n_radial=1, n_along=8, name="weft"),
    ]


def _blocked(counts, scratch):
    tows = _tows()
    params = {**PARAMS, "blocks": list(counts)}
    blocks = [block_matrix_mesh(tows, BOX, {**params, "block": b}, scratch) for b in range(int(np.prod(counts)))]
    return tows, blocks, join_blocks(blocks, tows, BOX, params)


@pytest.fixture(scope="module")
def whole(tmp_path_factory):
    return matrix_mesh(_tows(), BOX, PARAMS, tmp_path_factory.mktemp("whole"))


@pytest.fixture(scope="module")
def halves(tmp_path_factory):
    return _blocked((2, 1, 1), tmp_path_factory.mktemp("halves"))


@pytest.fixture(scope="module")
def quarters(tmp_path_factory):
    return _blocked((2, 2, 1), tmp_path_factory.mktemp("quarters"))


def _side_faces(mesh, side):
    elements, faces = mesh.boundary(side)
    centroids, normals, areas = face_geometry(mesh.nodes, mesh.tets, elements, faces)
    return centroids, normals, areas


@pytest.mark.heavy
@pytest.mark.parametrize("case", ["halves", "quarters"])
def test_joined_volume_matches_the_one_piece_mesh(case, whole, request):
    tows, blocks, joined = request.getfixturevalue(case)
    volumes, det = tet10_volumes(joined.nodes, joined.tets)
    assert det.min() > 0
    clipped = sum(surface_volume(clip_to_domain(skin_surface(t), BOX, t.name)) for t in tows)
    assert np.isclose(sum(joined.report["tow_volumes"].values()), clipped, rtol=1e-9)  # block pieces add up
    assert abs(volumes.sum() + clipped - BOX.volume) / BOX.volume < 0.01
    assert abs(volumes.sum() - whole.report["matrix_volume"]) / whole.report["matrix_volume"] < 0.01
    assert joined.report["route"] == "blocks" and len(joined.report["blocks"]) == len(blocks)
    assert len(joined.tets) == sum(len(b.tets) for b in blocks)
    assert np.array_equal(np.bincount(joined.block_of_tet), [len(b.tets) for b in blocks])


@pytest.mark.heavy
@pytest.mark.parametrize("case, pairs", [("halves", 1), ("quarters", 4)])
def test_interfaces_are_flat_matching_face_sets_on_the_shared_plane(case, pairs, request):
    _, _, joined = request.getfixturevalue(case)
    assert len(joined.interface_pairs) == pairs
    counts = joined.report["block_grid"]
    boxes = block_boxes(BOX.box, counts)
    for slave, master in joined.interfaces():
        cs, ns, a_s = _side_faces(joined, slave)
        cm, nm, a_m = _side_faces(joined, master)
        assert len(a_s) > 0 and len(a_m) > 0
        axis = "xyz".index(slave.split(":")[1][0])
        block = int(slave.split(":")[0].removeprefix("block"))
        assert block > int(master.split(":")[0].removeprefix("block"))  # ties point to lower blocks: no cycles
        plane = boxes[block][1 if slave.endswith("+") else 0, axis]
        # snapped onto the plane, except the few nodes fTetWild left farther than the snap limit
        for centroids in (cs, cm):
            off = np.abs(centroids[:, axis] - plane)
            assert off.max() < 0.25 * PARAMS["edge_length"] and np.mean(off < 1e-9) > 0.9, (off.max(), np.mean(off < 1e-9))
        # outward normals of the two sides are opposite (by area: fTetWild's output varies from run to run,
        # and a sliver face flattened by the snap has no direction of its own)
        for normals, areas, other in ((ns, a_s, nm), (nm, a_m, ns)):
            wrong = ~(normals[:, axis] * np.sign(other[:, axis].mean()) < 0)
            assert areas[wrong].sum() < 1e-3 * areas.sum(), (int(wrong.sum()), areas[wrong].sum() / areas.sum())
        # the matrix part of the plane is covered from both sides
        assert abs(a_s.sum() - a_m.sum()) / a_m.sum() < 0.02


@pytest.mark.heavy
def test_outer_sides_cover_the_domain_faces_like_the_one_piece_mesh(quarters, whole):
    _, _, joined = quarters
    for side in BOX_SIDES:
        _, _, blocked = _side_faces(joined, side)
        _, _, single = _side_faces(whole, side)
        assert abs(blocked.sum() - single.sum()) / single.sum() < 0.02, side
    # interface sides are not domain sides: none lies on the outer box planes of its own axis
    for name in joined.boundary_sides[len(BOX_SIDES):]:
        centroids, _, _ = _side_faces(joined, name)
        axis = "xyz".index(name.split(":")[1][0])
        assert np.all((centroids[:, axis] > LO[axis] + 1e-6) & (centroids[:, axis] < HI[axis] - 1e-6))


@pytest.mark.heavy
def test_every_tow_has_its_whole_cavity(quarters, whole):
    tows, blocks, joined = quarters
    assert joined.cavity_tows == tuple(t.name for t in tows)
    for tow in tows:
        e, f = joined.cavity(tow.name)
        _, _, area = face_geometry(joined.nodes, joined.tets, e, f)
        e1, f1 = whole.cavity(tow.name)
        _, _, area1 = face_geometry(whole.nodes, whole.tets, e1, f1)
        assert abs(area.sum() - area1.sum()) / area1.sum() < 0.02
        assert sum(tow.name in b.cavity_tows for b in blocks) >= 2  # both tows cross block faces


@pytest.mark.heavy
def test_faces_of_different_blocks_share_no_node(quarters):
    _, blocks, joined = quarters
    corners = joined.tets[:, :4]
    block_of_node = np.full(len(joined.nodes), -1)
    for b in range(len(blocks)):
        used = np.unique(corners[joined.block_of_tet == b])
        assert np.all(block_of_node[used] == -1)
        block_of_node[used] = b


@pytest.mark.heavy
def test_a_block_meshed_without_a_tow_it_holds_is_refused(tmp_path):
    tows = _tows()
    params = {**PARAMS, "blocks": [2, 1, 1]}
    blocks = [block_matrix_mesh(tows if b == 0 else tows[:1], BOX, {**params, "block": b}, tmp_path) for b in range(2)]
    with pytest.raises(GeometryError, match=r"weft.*block 1"):
        join_blocks(blocks, tows, BOX, params)


def test_interface_names_say_block_and_side():
    assert interface_side(3, "y-") == "block3:y-"


@pytest.mark.heavy
def test_the_join_lists_each_blocks_warnings_and_sums_the_off_domain_faces(halves):
    """A block's missing-matrix warning reaches the joined report, named by its block; the blocks here have none."""
    import dataclasses

    tows, blocks, joined = halves
    assert joined.report["warnings"] == [] and joined.report["off_domain_faces"] == 0
    flagged = dataclasses.replace(blocks[1], report={**blocks[1].report, "warnings": ["matrix missing"], "off_domain_faces": 7,
                                                     "off_domain_area": 0.5})
    again = join_blocks([blocks[0], flagged], tows, BOX, {**PARAMS, "blocks": [2, 1, 1]})
    assert again.report["warnings"] == ["block 1: matrix missing"]
    assert again.report["off_domain_faces"] == 7 and again.report["off_domain_area"] == pytest.approx(0.5)
    assert again.report["blocks"][1]["off_domain_area"] == pytest.approx(0.5)
