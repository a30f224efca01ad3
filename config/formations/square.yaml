# Experiment 1 of the paper (Section III-D): four UAVs in a square of 2 m edge.
# G is the complete graph K4 (4 sides + 2 diagonals), which makes the square rigid.
formation:
  name: square
  type: square          # square | tetrahedron | graph
  edge_m: 2.0           # desired side length [m], (0, 20]
  altitude_m: 1.5       # nominal flight height above ground [m] (NED z = -altitude)
