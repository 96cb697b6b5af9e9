# A 3D orthogonal weave with binders turning through the thickness (the paper's architecture, reduced
# layer count so it runs in minutes). The paper-sized cell is workflows/orthogonal_3d_paper.yaml.
name: orthogonal_3d
units: mm
geometry:
  source: generator
  generator:
    kind: orthogonal_3d
    preset: small
tows:
  fiber_element_size: 0.2
  perimeter_seeds: 24
  through_thickness: 2
matrix:
  edge_length: 0.3
  epsilon: 2.0e-3
