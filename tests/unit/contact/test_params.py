import pytest

from wovenflow.contact.params import read_params
from wovenflow.errors import InputError


def test_defaults_and_derived(params):
    p = read_params(params)
    assert p.clearance == pytest.approx(0.25e-3)
    assert p.target_gap == pytest.approx(0.25e-3)
    assert p.counts("weft", "warp") and p.counts("binder", "weft") and not p.counts("warp", "binder")
    params.pop("depenetrate_surfaces")  # the pipeline drops it for the mesh and touch stages
    assert read_params(params).depenetrate_surfaces


@pytest.mark.parametrize(
    ("key", "value"),
    [("move_direction", "sideways"), ("penetration_tolerance", 0.0), ("min_gap", -1.0), ("touching_roles", [["warp"]])],
)
def test_bad_values_name_the_field(params, key, value):
    params[key] = value
    with pytest.raises(InputError) as err:
        read_params(params)
    assert err.value.field == f"contact.{key}"


def test_missing_key_is_an_input_error(params):
    del params["critical_distance"]
    with pytest.raises(InputError, match="critical_distance"):
        read_params(params)
