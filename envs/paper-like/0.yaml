# A random paper-like world (seed 1000): the paper's 10 m cube, start and goal,
# seven spheres and two cylinders placed at random, the straight start-goal line blocked.
# For checking that the planners' figures hold beyond the bundled A, B and C.
name: paper-like-0
bounds:
  min: [0, 0, 0]
  max: [10, 10, 10]
start: [0, 0, 2]
goal: [10, 10, 5]
safety_margin: 0.0
obstacles:
- sphere:
    center: [4.44, 7.16, 1.57]
    radius: 1.12
- sphere:
    center: [5.41, 1.52, 3.58]
    radius: 0.84
- sphere:
    center: [5.47, 8.08, 6.57]
    radius: 1.4
- sphere:
    center: [5.31, 4.16, 5.73]
    radius: 1.31
- sphere:
    center: [8.42, 7.75, 5.14]
    radius: 0.95
- sphere:
    center: [3.59, 7.35, 2.79]
    radius: 0.93
- sphere:
    center: [3.15, 6.11, 5.12]
    radius: 1.38
- cylinder:
    center: [2.83, 8.36]
    radius: 0.62
    z_min: 0.0
    z_max: 6.36
- cylinder:
    center: [3.42, 3.76]
    radius: 0.69
    z_min: 0.0
    z_max: 6.29
