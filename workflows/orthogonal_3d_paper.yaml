# The seed paper's 3D orthogonal unit cell (2.56 / 2.88 mm spacings, 8 warp layers, one binder per dent,
# plate ~3.2 mm) at the paper's 0.2 mm element size. Used by `make bench`.
name: orthogonal_3d_paper
units: mm
geometry:
  source: generator
  generator:
    kind: orthogonal_3d
    preset: paper
tows:
  fiber_element_size: 0.2
  perimeter_seeds: 40
  through_thickness: 2
matrix:
  edge_length: 0.2
  epsilon: 2.0e-3
