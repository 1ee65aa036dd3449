# Environment A, after the paper's section 5.1 (Table 2): a 10 m cube, seven spheres of
# different radii and two cylinders. The straight start-goal line is blocked, and the
# start-goal midpoint (5, 5, 3.5) lies inside a sphere, so the middle point must move.
name: A
bounds: {min: [0, 0, 0], max: [10, 10, 10]}
start: [0, 0, 2]
goal: [10, 10, 5]
safety_margin: 0.0
obstacles:
  - sphere:   {center: [5.0, 5.0, 3.5], radius: 1.2}
  - sphere:   {center: [2.5, 2.8, 2.4], radius: 0.8}
  - sphere:   {center: [7.6, 7.3, 4.6], radius: 0.9}
  - sphere:   {center: [3.2, 6.8, 5.5], radius: 1.5}
  - sphere:   {center: [7.0, 3.0, 2.0], radius: 1.3}
  - sphere:   {center: [1.8, 5.5, 2.5], radius: 1.0}
  - sphere:   {center: [8.0, 5.2, 7.0], radius: 1.1}
  - cylinder: {center: [4.2, 1.8], radius: 0.7, z_min: 0, z_max: 6}
  - cylinder: {center: [6.2, 8.2], radius: 0.6, z_min: 0, z_max: 7}
