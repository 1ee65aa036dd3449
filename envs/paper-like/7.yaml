# A random paper-like world (seed 1007): the paper's 10 m cube, start and goal,
# seven spheres and two cylinders placed at random, the straight start-goal line blocked.
# For checking that the planners' figures hold beyond the bundled A, B and C.
name: paper-like-7
bounds:
  min: [0, 0, 0]
  max: [10, 10, 10]
start: [0, 0, 2]
goal: [10, 10, 5]
safety_margin: 0.0
obstacles:
- sphere:
    center: [8.01, 7.36, 7.07]
    radius: 1.26
- sphere:
    center: [6.39, 4.33, 6.89]
    radius: 1.15
- sphere:
    center: [8.19, 7.79, 7.47]
    radius: 1.13
- sphere:
    center: [2.47, 3.51, 2.31]
    radius: 1.37
- sphere:
    center: [1.6, 6.17, 7.23]
    radius: 0.92
- sphere:
    center: [2.71, 7.28, 7.75]
    radius: 1.06
- sphere:
    center: [7.3, 3.44, 2.15]
    radius: 0.92
- cylinder:
    center: [7.11, 5.71]
    radius: 0.66
    z_min: 0.0
    z_max: 7.77
- cylinder:
    center: [4.69, 8.36]
    radius: 0.53
    z_min: 0.0
    z_max: 6.38
