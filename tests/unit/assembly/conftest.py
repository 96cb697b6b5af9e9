"""Fixtures: tiny box-tow cases (see synthetic_case.py)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import pytest
from synthetic_case import box_case, default_params

from wovenflow.assembly import assemble

TWO_TOWS = (("tow_a", (1, 3), (1, 3), (1, 0, 0)), ("tow_b", (3, 5), (1, 3), (0, 1, 0)))


@pytest.fixture
def params():
    return default_params()


@pytest.fixture
def single_case():
    return box_case()


@pytest.fixture
def two_case():
    return box_case((3, 6, 4), 1.0, TWO_TOWS)


@pytest.fixture
def single_model(single_case, params):
    return assemble(*single_case, params)


@pytest.fixture
def two_model(two_case, params):
    return assemble(*two_case, params)
