"""Position tolerance of each ``*Tie``: large enough for the slaves the mesh puts off their master surface.

A tie's slave nodes do not lie exactly on the master faces: the matrix cavity follows the tow skin only within
fTetWild's envelope, and where the touch gaps are closed (``matrix.close_gaps``) the cavity steps away from the
skin by up to the contact critical distance near the rim of a touch patch. Both solvers leave a slave farther
from the master surface than the tie's position tolerance untied, with a warning and no error:

* CalculiX manual, ``*TIE`` (tied contact): an MPC ties a slave node to a master face only if the orthogonal
  distance between the node and the face does not exceed POSITION TOLERANCE and the node's projection lies
  within the face (or not farther outside it, parallel to the face, than the default tolerance of 2.5 % of a
  typical element); otherwise ``gentiedmpc`` warns "no tied MPC generated for node N ... too far away".
  On the bundled plain weave a fixed tolerance of a quarter element left 321 of 13,106 tow/matrix slaves
  untied, at orthogonal distances of 0.045-0.067 mm against 0.043 mm.
* Abaqus Keywords Reference, ``*TIE``: POSITION TOLERANCE is the distance within which slave nodes are tied;
  those farther from the master surface are not, with a warning; ``ADJUST=NO`` leaves tied slaves in place.
  With node-based slave surfaces (as written here) Abaqus uses the node-to-surface formulation (Analysis
  User's Guide, "Mesh tie constraints"): each slave node follows the point of the master surface closest to it.

An untied node is a free surface inside the model: a crack no analyst asked for. The distance that counts is
the solver's own: for CalculiX orthogonal, to a face the node projects into (not the distance to the nearest
point; on a curved tow skin it is larger than the true gap, so the tolerance cannot be derived from measured
gaps alone); for Abaqus the distance to the master surface's closest point. ``testing/tie_reach.py``
measures both. Each tie gets half the
element size (the cube root of the median tow element volume): it covers the projection distances measured
(at most 0.39 of it on the plain weave), and is well under a tow's thickness, so a slave is never tied across
its tow to the far side of the cavity (both solvers take the nearest master face).

Measured on the bundled plain weave (element size 0.172 mm, tolerance 0.086 mm): CalculiX ties every slave
(0 untied, was 321) and the check modulus rises by 1.9 %, 20.25 to 20.64 GPa. In ``model.inp`` 29 of the
366 tow/matrix cohesive slaves of each tow used to lie beyond it (0.086-0.19 mm from the cavity): cohesive
nodes at the rim of a closed touch gap, 0.023-0.030 mm from the partner tow, facing the void where the matrix
was kept out, so a free face of the cohesive layer. The assembly now moves those rim faces (34 per tow) into
the touch patch they face (``assembly/rims.py``): 0 slaves of any tie lie beyond the tolerance, measured as
Abaqus measures it (distance to the master surface, ``testing/tie_reach.py``; largest 0.085 mm);
``model_ccx.inp`` is unchanged (byte for byte), so is its check. Every moved face has the partner's
tow/tow layer facing back within the tolerance (136 of 136; 1,448 of 1,474 on the orthogonal weave below),
so two half-strength layers meet there, as at every touch face. By CalculiX's stricter face-only projection
31-36 cavity slaves per tow would still project into no cavity face within the tolerance (60-65 before):
nodes 0.005-0.085 mm from the cavity just outside a convex ridge of it near the rim. On
``workflows/orthogonal_3d.yaml`` (90,640 elements, tolerance 0.065 mm) 1,474 rim faces move and the cavity
slaves beyond the tolerance drop from 1,263 of 15,424 to 99 of 14,229; those 99 lie 0.066-0.49 mm from the
cavity and (but one) 0.09-0.45 mm from the nearest tow, voids wider than the tolerance that the matrix does
not fill: not a rim, left as they are. Measuring every slave's gap in the deck
writer was tried and dropped: it took 5-7 s of a 1.38 M-element deck (1,485 ties), against 11 s for the
whole deck without it; the assembly measures the rim faces only (nodes near a partner's skin, against
the master triangles near them): 0.36 s of a 0.7 s assembly on the orthogonal weave (profiled, loaded machine).
"""

from __future__ import annotations

# the rule's fraction lives with the assembly, which needs it to place the rim faces (assembly/rims.py)
from wovenflow.assembly.rims import TIE_TOLERANCE

__all__ = ["TIE_TOLERANCE", "position_tolerance", "tolerance_comment"]


def position_tolerance(element_size: float) -> float:
    """The ``*Tie`` position tolerance (length unit) for tow elements of ``element_size`` (length unit, > 0)."""
    if not element_size > 0:
        raise ValueError(f"the element size must be positive, got {element_size!r}")
    return TIE_TOLERANCE * float(element_size)


def tolerance_comment(element_size: float) -> str:
    """The deck comment that states the rule, written once before the ties."""
    return (f"** tie position tolerance {position_tolerance(element_size):.6g}: {TIE_TOLERANCE:g} x the element size "
            f"{element_size:.6g} (cube root of the median tow element volume); see wovenflow/export/tie_gaps.py\n")
