"""Property: two flat tows touch exactly when their gap is within the critical distance."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from wovenflow.contact import detect_touch
from wovenflow.contact.touch import skin_face_areas
from wovenflow.testing.meshes import box_tow_mesh

DC = 0.02
PARAMS = {
    "penetration_tolerance": 1.0e-3,
    "critical_distance": DC,
    "min_gap": 0.0,
    "max_iterations": 50,
    "max_displacement": 0.5,
    "move_direction": "normal",
    "touching_roles": [["warp", "weft"]],
}


@settings(max_examples=25, deadline=None)
@given(
    gap=st.floats(min_value=0.0, max_value=3 * DC).filter(lambda g: abs(g - DC) > 1e-6),
    x0=st.floats(min_value=0.3, max_value=1.2),
    width=st.floats(min_value=0.6, max_value=1.5),
)
def test_touch_iff_gap_within_critical_distance(gap, x0, width):
    a = box_tow_mesh((0, 0, 0), (3, 1, 0.3), (12, 4, 2), axis=0, name="a", role="warp")
    b = box_tow_mesh((x0, -0.5, 0.3 + gap), (x0 + width, 1.5, 0.6 + gap), (3, 8, 2), axis=1, name="b", role="weft")
    t = detect_touch(a, [b], PARAMS)
    assert (t.partners == ("b",)) == (gap <= DC)
    rep = t.report["touch"]
    touched = rep["partners"].get("b", {}).get("area", 0.0)
    # the patch: the warp's top faces (grid spacing 0.25 in x, width 1) whose two node columns are within
    # dc of the weft, i.e. under its footprint grown by sqrt(dc^2 - gap^2)
    if gap <= DC:
        grow = np.sqrt(DC**2 - gap**2)
        i0, i1 = np.ceil((x0 - grow) / 0.25 - 1e-12), np.floor((x0 + width + grow) / 0.25 + 1e-12)
        assert np.isclose(touched, 0.25 * max(i1 - i0, 0))
    else:
        assert touched == 0.0
    assert np.isclose(rep["matrix_area"] + touched, skin_face_areas(a).sum())
