name: bad_case
geometry:
  source: sections
  tows: "tows/*.json"
  domain: {box: [[-2.0, -1.5, -0.5], [2.0, 1.5, 0.5]]}
