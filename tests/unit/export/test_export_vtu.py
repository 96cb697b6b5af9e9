import meshio
import numpy as np

from wovenflow.export.vtu import vtu_bytes


def test_vtu_round_trip_with_cell_data(two_model, tmp_path):
    path = tmp_path / "model.vtu"
    path.write_bytes(vtu_bytes(two_model))
    mesh = meshio.read(path)  # meshio merges neighbouring blocks of one cell type on reading
    np.testing.assert_allclose(mesh.points, two_model.nodes)
    cells = {c.type: c.data for c in mesh.cells}
    np.testing.assert_array_equal(cells["tetra10"], two_model.tets)
    np.testing.assert_array_equal(cells["hexahedron"], np.concatenate([two_model.hexahedra, two_model.coh8]))
    data = {k: np.concatenate(v) for k, v in mesh.cell_data.items()}
    for name in ("part", "tow", "role", "material", "axis1", "axis2", "axis3", "interface", "quality"):
        assert name in data, name
    t, h, c = len(two_model.tets), len(two_model.hexahedra), len(two_model.coh8)
    np.testing.assert_array_equal(data["part"], np.repeat([0, 1, 2], [t, h, c]))
    np.testing.assert_array_equal(data["tow"][t:t + h], two_model.hex_tow)
    np.testing.assert_allclose(data["axis1"][t:t + h], two_model.orientations[:, 0])
    np.testing.assert_array_equal(data["interface"][t + h:], np.where(two_model.coh8_partner < 0, 1, 2))
    np.testing.assert_array_equal(data["interface"][: t + h], 0)
    # structured cubes: perfect hexahedra; Kuhn tets have mean ratio well above 0
    np.testing.assert_allclose(data["quality"][t:t + h], 1.0)
    assert data["quality"][:t].min() > 0.5
