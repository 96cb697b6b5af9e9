# Tow surfaces from files (STL), with the defects real tools leave: near-duplicate vertices, a flipped
# triangle, a small hole, open ends where the domain cut a tow. All are repaired and reported.
name: surfaces_example
units: mm
geometry:
  source: surfaces
  tows: "data/surfaces/tows/*.stl"
  domain: data/surfaces/domain.stl
  roles: {"warp*": warp, "weft*": weft}
tows:
  fiber_element_size: 0.3
  perimeter_seeds: 24
matrix:
  edge_length: 0.4
  epsilon: 2.0e-3
