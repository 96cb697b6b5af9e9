"""A neighbour read through its stored skin index (issue 23): the same answers, work that follows the overlap.

The skin index (:meth:`TowMesh.with_skin_index`, chunk boxes of consecutive skin faces and the largest
triangle) lets a pair solve crop a neighbour without a pass over its whole skin. Checked here: the crop,
the box and the largest triangle are those of the whole-skin scan bit for bit; the de-penetration and
touch outputs are those of the neighbour without index (the scan path); and the skin faces a pair reads
from the neighbour do not grow with the neighbour's length.
"""

import dataclasses

import numpy as np
import pytest

from wovenflow.contact import detect_touch
from wovenflow.contact import touch as touch_module
from wovenflow.contact.chunks import ChunkedSkin, chunked
from wovenflow.contact.crop import crop_triangles
from wovenflow.contact.meshes import depenetrate_mesh, inverted_elements
from wovenflow.contact.pairs import signed_distances
from wovenflow.contact.skin import mesh_skin
from wovenflow.data.towmesh import SKIN_CHUNK
from wovenflow.testing.meshes import box_tow_mesh, cylinder_tow_mesh


def _crop_fields(crop):
    return (crop.point_ids, crop.triangles, crop.triangle_ids, crop.triangle_map, crop.core, crop.rest_lo, crop.rest_hi)


def test_index_crop_is_the_scanned_crop():
    mesh = cylinder_tow_mesh(0.4, 0.2, 3.0, axis=(1.0, 0.3, 0.2), n_along=40, name="t").with_skin_index()
    chunks = chunked(mesh)
    assert chunks is not None and len(mesh.skin_chunks) > 4
    triangles = mesh.skin_triangles()[0]
    skin = mesh_skin(mesh, 0.5, "normal")
    assert np.array_equal(chunks.bounds, skin.bounds)
    assert chunks.triangle_size == skin.triangle_size
    rng = np.random.default_rng(3)
    lo_all, hi_all = skin.bounds
    for _ in range(40):
        a, b = rng.uniform(lo_all - 0.2, hi_all + 0.2, size=(2, 3))
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        scanned = crop_triangles(mesh.nodes, triangles, lo, hi)
        for got, want in zip(_crop_fields(chunks.crop(lo, hi)), _crop_fields(scanned), strict=True):
            assert np.array_equal(got, want)


def test_moved_nodes_get_their_own_index():
    mesh = box_tow_mesh((0, 0, 0), (4, 1, 0.5), (16, 4, 2), name="a").with_skin_index()
    moved = mesh.with_nodes(mesh.nodes * 2.0)
    assert moved.has_skin_index
    assert np.array_equal(moved.skin_chunks, 2.0 * mesh.skin_chunks)
    assert moved.skin_triangle_size == pytest.approx(2.0 * mesh.skin_triangle_size, rel=1e-15)
    # no index before, none after (meshes from older stores keep the scan path)
    plain = box_tow_mesh((0, 0, 0), (4, 1, 0.5), (16, 4, 2), name="a")
    assert not plain.with_nodes(plain.nodes).has_skin_index and chunked(plain) is None


def _crossing(length: float):
    """A long tow ``a`` along x (0.1 long elements) and a short one ``b`` along y pressed 0.1 into its middle."""
    a = cylinder_tow_mesh(0.5, 0.5, length, axis=(1, 0, 0), n_along=int(10 * length), name="a", role="warp")
    b = cylinder_tow_mesh(0.5, 0.5, 3.0, axis=(0, 1, 0), center=(0, 0, 0.9), n_along=30, name="b", role="weft")
    return a.with_skin_index(), b.with_skin_index()


def _without_index(mesh):
    return dataclasses.replace(mesh, skin_chunks=np.zeros((0, 2, 3)), skin_triangle_size=-1.0)


def test_depenetration_and_touch_equal_the_scan(params):
    a, b = _crossing(4.0)
    for own, other in ((b, a), (a, b)):
        new = depenetrate_mesh(own, [other], params)
        old = depenetrate_mesh(own, [_without_index(other)], params)
        assert np.array_equal(new.nodes, old.nodes)
        assert new.report["depenetration"] == old.report["depenetration"]
        assert new.report["depenetration"]["nodes_moved"] > 0
        assert inverted_elements(new.nodes, new) == 0
    # the two moved tows no longer interpenetrate: no node of either inside the other
    ma, mb = depenetrate_mesh(a, [b], params), depenetrate_mesh(b, [a], params)
    for x, y in ((ma, mb), (mb, ma)):
        sd = signed_distances(np.asarray(x.nodes), np.asarray(y.nodes), y.skin_triangles()[0])
        assert sd.min() > -1e-9
    for own, other in ((mb, ma), (ma, mb)):
        new_t = detect_touch(own, [other], params)
        old_t = detect_touch(own, [_without_index(other)], params)
        scan_t = detect_touch(_without_index(own), [_without_index(other)], params)  # own nodes scanned too
        assert new_t.partners == old_t.partners == scan_t.partners == (other.name,)
        assert np.array_equal(new_t.skin_partner, old_t.skin_partner)
        assert np.array_equal(new_t.skin_partner, scan_t.skin_partner)
        assert new_t.report == old_t.report == scan_t.report


def _faces_read(monkeypatch, run):
    read = []
    quads = ChunkedSkin.quads

    def counted(self, rows):
        read.append(len(rows))
        return quads(self, rows)

    monkeypatch.setattr(ChunkedSkin, "quads", counted)
    run()
    monkeypatch.undo()
    return sum(read)


def test_faces_read_per_pair_do_not_follow_the_neighbour_length(params, monkeypatch):
    reads, faces, own_tested = [], [], []
    for length in (8.0, 32.0):
        a, b = _crossing(length)
        moved = depenetrate_mesh(b, [a], params)
        assert moved.report["depenetration"]["pairs"]["a"]["converged"]
        depenetrate = _faces_read(monkeypatch, lambda a=a, b=b: depenetrate_mesh(b, [a], params))
        touch = _faces_read(monkeypatch, lambda a=a, moved=moved: detect_touch(moved, [a], params))
        reads.append((depenetrate, touch))
        # the long tow's own task tests only its skin nodes in the chunks near the short neighbour
        tested = []
        in_box = touch_module._in_box
        def counted_in_box(p, lo, hi, tested=tested, in_box=in_box):
            tested.append(len(p))
            return in_box(p, lo, hi)

        monkeypatch.setattr(touch_module, "_in_box", counted_in_box)
        detect_touch(a, [b], params)
        monkeypatch.undo()
        own_tested.append(sum(tested))
        faces.append(len(a.skin_element))
    assert faces[1] > 3 * faces[0]
    assert own_tested[0] == own_tested[1] > 0
    # the same faces around the crossing, whatever the length (no fallback to the whole skin, which reads
    # every face); this symmetric pair's chunks also align the same way, so the counts are equal
    assert reads[0] == reads[1]
    assert 0 < max(reads[1]) < faces[1] / 2
    assert min(reads[1]) > SKIN_CHUNK
