# Environment B, after the paper's section 5.2 (Table 3): a simple world in the 10 m cube.
# One sphere sits on the straight start-goal line; the rest stand aside.
name: B
bounds: {min: [0, 0, 0], max: [10, 10, 10]}
start: [0, 0, 2]
goal: [10, 10, 5]
safety_margin: 0.0
obstacles:
  - sphere:   {center: [4.6, 4.8, 3.3], radius: 1.0}
  - sphere:   {center: [7.5, 3.0, 6.0], radius: 1.2}
  - cylinder: {center: [2.5, 6.5], radius: 0.9, z_min: 0, z_max: 7}
  - box:      {min: [7.0, 7.5, 0.0], max: [8.5, 9.0, 3.0]}
