# Tows given as series of cross sections (JSON and CSV files, varying point counts, shifted start points and
# alternating directions), resampled and connected into tow surfaces.
name: sections_example
units: mm
geometry:
  source: sections
  tows: "data/sections/tows/*"
  domain: {box: [[0, 0, -0.31], [4.8, 4.8, 0.31]]}
  roles: {"warp*": warp, "weft*": weft}
tows:
  fiber_element_size: 0.3
  perimeter_seeds: 24
matrix:
  edge_length: 0.4
  epsilon: 2.0e-3
