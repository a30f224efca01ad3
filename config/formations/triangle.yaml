# Any graph G with desired distances, as data (ids are 1-based, as in the paper).
# Here: three UAVs at the corners of a 2 m equilateral triangle, all three edges.
formation:
  name: triangle
  type: graph
  agents: 3
  nominal_positions_ned_m:      # optional; when given, they must satisfy the desired distances
    - [0.0, 0.0, -1.5]
    - [2.0, 0.0, -1.5]
    - [1.0, 1.7320508075688772, -1.5]
  edges:
    - {i: 1, j: 2, desired_m: 2.0}
    - {i: 2, j: 3, desired_m: 2.0}
    - {i: 1, j: 3, desired_m: 2.0}
