# The demo: a 2x2 plain weave unit cell from the built-in generator, meshed end to end.
# Lengths in mm. Run it with `make demo` or `wovenflow run workflows/plain_weave.yaml`.
name: plain_weave
units: mm
geometry:
  source: generator
  generator:
    kind: plain_weave
    params:
      warp_spacing: 2.4
      weft_spacing: 2.4
      warp_width: 2.0
      weft_width: 2.0
      warp_thickness: 0.25
      weft_thickness: 0.25
tows:
  fiber_element_size: 0.3
  perimeter_seeds: 24
  through_thickness: 2
contact:
  critical_distance: 0.03
matrix:
  edge_length: 0.3
  epsilon: 2.0e-3
analysis:
  load_direction: x
