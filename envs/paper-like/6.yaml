# A random paper-like world (seed 1006): the paper's 10 m cube, start and goal,
# seven spheres and two cylinders placed at random, the straight start-goal line blocked.
# For checking that the planners' figures hold beyond the bundled A, B and C.
name: paper-like-6
bounds:
  min: [0, 0, 0]
  max: [10, 10, 10]
start: [0, 0, 2]
goal: [10, 10, 5]
safety_margin: 0.0
obstacles:
- sphere:
    center: [3.66, 3.27, 2.96]
    radius: 0.89
- sphere:
    center: [4.17, 1.65, 6.84]
    radius: 1.18
- sphere:
    center: [4.29, 3.48, 3.73]
    radius: 1.07
- sphere:
    center: [7.03, 6.24, 5.94]
    radius: 1.0
- sphere:
    center: [5.09, 3.12, 7.82]
    radius: 1.23
- sphere:
    center: [7.48, 6.33, 1.82]
    radius: 0.92
- sphere:
    center: [8.45, 3.88, 7.92]
    radius: 0.99
- cylinder:
    center: [2.6, 6.47]
    radius: 0.67
    z_min: 0.0
    z_max: 5.59
- cylinder:
    center: [2.94, 7.37]
    radius: 0.55
    z_min: 0.0
    z_max: 6.16
