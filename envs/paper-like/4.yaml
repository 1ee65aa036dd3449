# A random paper-like world (seed 1004): the paper's 10 m cube, start and goal,
# seven spheres and two cylinders placed at random, the straight start-goal line blocked.
# For checking that the planners' figures hold beyond the bundled A, B and C.
name: paper-like-4
bounds:
  min: [0, 0, 0]
  max: [10, 10, 10]
start: [0, 0, 2]
goal: [10, 10, 5]
safety_margin: 0.0
obstacles:
- sphere:
    center: [1.51, 2.41, 2.47]
    radius: 1.07
- sphere:
    center: [5.84, 7.36, 2.38]
    radius: 1.19
- sphere:
    center: [3.42, 7.27, 5.99]
    radius: 0.95
- sphere:
    center: [1.78, 4.94, 3.77]
    radius: 1.48
- sphere:
    center: [6.96, 6.8, 8.48]
    radius: 1.34
- sphere:
    center: [6.78, 5.02, 4.23]
    radius: 0.86
- sphere:
    center: [1.75, 7.01, 6.24]
    radius: 1.11
- cylinder:
    center: [2.99, 7.1]
    radius: 0.54
    z_min: 0.0
    z_max: 7.81
- cylinder:
    center: [7.14, 5.78]
    radius: 0.6
    z_min: 0.0
    z_max: 6.24
