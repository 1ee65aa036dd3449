# A random paper-like world (seed 1005): the paper's 10 m cube, start and goal,
# seven spheres and two cylinders placed at random, the straight start-goal line blocked.
# For checking that the planners' figures hold beyond the bundled A, B and C.
name: paper-like-5
bounds:
  min: [0, 0, 0]
  max: [10, 10, 10]
start: [0, 0, 2]
goal: [10, 10, 5]
safety_margin: 0.0
obstacles:
- sphere:
    center: [2.08, 8.01, 3.51]
    radius: 1.25
- sphere:
    center: [7.34, 8.34, 2.64]
    radius: 1.15
- sphere:
    center: [6.52, 3.88, 8.11]
    radius: 0.92
- sphere:
    center: [6.17, 4.97, 4.63]
    radius: 1.47
- sphere:
    center: [6.71, 2.67, 7.03]
    radius: 1.38
- sphere:
    center: [5.09, 1.66, 7.5]
    radius: 1.35
- sphere:
    center: [1.89, 7.56, 5.72]
    radius: 1.1
- cylinder:
    center: [7.79, 2.99]
    radius: 0.78
    z_min: 0.0
    z_max: 6.44
- cylinder:
    center: [5.47, 4.15]
    radius: 0.66
    z_min: 0.0
    z_max: 7.35
