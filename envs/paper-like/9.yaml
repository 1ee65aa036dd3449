# A random paper-like world (seed 1009): the paper's 10 m cube, start and goal,
# seven spheres and two cylinders placed at random, the straight start-goal line blocked.
# For checking that the planners' figures hold beyond the bundled A, B and C.
name: paper-like-9
bounds:
  min: [0, 0, 0]
  max: [10, 10, 10]
start: [0, 0, 2]
goal: [10, 10, 5]
safety_margin: 0.0
obstacles:
- sphere:
    center: [7.5, 8.13, 5.32]
    radius: 1.48
- sphere:
    center: [6.6, 5.81, 7.6]
    radius: 1.39
- sphere:
    center: [5.95, 4.73, 8.02]
    radius: 0.97
- sphere:
    center: [6.71, 2.01, 5.76]
    radius: 1.07
- sphere:
    center: [7.58, 3.7, 5.17]
    radius: 1.15
- sphere:
    center: [1.94, 3.22, 7.31]
    radius: 0.99
- sphere:
    center: [4.49, 4.09, 4.61]
    radius: 1.35
- cylinder:
    center: [2.34, 3.19]
    radius: 0.59
    z_min: 0.0
    z_max: 6.57
- cylinder:
    center: [2.27, 5.96]
    radius: 0.53
    z_min: 0.0
    z_max: 7.63
