# The seed paper's 3D orthogonal unit cell, 98 tows (4 warp stacks of 8, 7 weft columns of 9, 3 binders;
# 2.56 / 2.88 mm spacings, 20.16 x 10.24 x 3.3 mm) at the paper's 0.2 mm element size. Used by `make bench`.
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
  # the envelope is relative to the domain diagonal (22.9 mm here): 1e-3 is 0.023 mm; 2e-3 made the
  # ~0.18 mm thin tow cavities about 7.8 % too big (measured on a quarter of the cell)
  epsilon: 1.0e-3
  # 16 blocks of 5.04 x 2.56 mm, each meshed by its own task: fTetWild runs on one core and its time
  # follows the tow surface it tracks, so the blocks spread the matrix over every worker
  blocks: [4, 4, 1]
