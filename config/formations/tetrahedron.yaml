# Experiment 2 of the paper (Section III-D): a regular tetrahedron, all six edges equal.
formation:
  name: tetrahedron
  type: tetrahedron
  edge_m: 2.0
  altitude_m: 1.5       # height of the lowest vertex plane's centroid [m]
