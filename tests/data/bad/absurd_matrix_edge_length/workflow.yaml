name: bad_case
geometry:
  source: generator
  generator: {kind: plain_weave, params: {warp_width: 2.0, weft_width: 2.0}}
matrix: {edge_length: 1.0e-4}
