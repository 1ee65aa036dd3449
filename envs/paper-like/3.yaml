# A random paper-like world (seed 1003): the paper's 10 m cube, start and goal,
# seven spheres and two cylinders placed at random, the straight start-goal line blocked.
# For checking that the planners' figures hold beyond the bundled A, B and C.
name: paper-like-3
bounds:
  min: [0, 0, 0]
  max: [10, 10, 10]
start: [0, 0, 2]
goal: [10, 10, 5]
safety_margin: 0.0
obstacles:
- sphere:
    center: [2.81, 3.3, 4.96]
    radius: 1.26
- sphere:
    center: [6.76, 6.56, 3.88]
    radius: 1.22
- sphere:
    center: [8.29, 6.45, 3.02]
    radius: 0.9
- sphere:
    center: [6.45, 7.54, 4.23]
    radius: 0.88
- sphere:
    center: [5.25, 5.2, 7.31]
    radius: 0.88
- sphere:
    center: [8.29, 6.48, 2.09]
    radius: 1.39
- sphere:
    center: [4.84, 6.52, 5.05]
    radius: 0.89
- cylinder:
    center: [7.8, 2.61]
    radius: 0.61
    z_min: 0.0
    z_max: 6.56
- cylinder:
    center: [4.12, 5.46]
    radius: 0.78
    z_min: 0.0
    z_max: 5.44
