# A random paper-like world (seed 1002): the paper's 10 m cube, start and goal,
# seven spheres and two cylinders placed at random, the straight start-goal line blocked.
# For checking that the planners' figures hold beyond the bundled A, B and C.
name: paper-like-2
bounds:
  min: [0, 0, 0]
  max: [10, 10, 10]
start: [0, 0, 2]
goal: [10, 10, 5]
safety_margin: 0.0
obstacles:
- sphere:
    center: [4.17, 4.0, 6.73]
    radius: 1.07
- sphere:
    center: [3.86, 5.38, 2.81]
    radius: 0.88
- sphere:
    center: [7.38, 4.32, 8.0]
    radius: 1.04
- sphere:
    center: [4.06, 8.43, 3.48]
    radius: 0.82
- sphere:
    center: [1.52, 7.22, 2.51]
    radius: 0.91
- sphere:
    center: [3.27, 6.8, 3.83]
    radius: 0.82
- sphere:
    center: [2.02, 5.66, 1.67]
    radius: 0.97
- cylinder:
    center: [2.44, 2.98]
    radius: 0.71
    z_min: 0.0
    z_max: 7.78
- cylinder:
    center: [3.23, 4.33]
    radius: 0.68
    z_min: 0.0
    z_max: 5.4
