name: bad_case
geometry:
  source: surfaces
  tows: "tows/*"
  domain: domain.stl
  repair: true
tows: {fiber_element_size: 0.4, perimeter_seeds: 16}
matrix: {edge_length: 0.5, epsilon: 0.002}
