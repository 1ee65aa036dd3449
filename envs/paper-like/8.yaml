# A random paper-like world (seed 1008): the paper's 10 m cube, start and goal,
# seven spheres and two cylinders placed at random, the straight start-goal line blocked.
# For checking that the planners' figures hold beyond the bundled A, B and C.
name: paper-like-8
bounds:
  min: [0, 0, 0]
  max: [10, 10, 10]
start: [0, 0, 2]
goal: [10, 10, 5]
safety_margin: 0.0
obstacles:
- sphere:
    center: [2.67, 7.19, 3.02]
    radius: 1.49
- sphere:
    center: [8.38, 7.41, 4.29]
    radius: 0.82
- sphere:
    center: [3.39, 4.11, 2.82]
    radius: 0.94
- sphere:
    center: [4.44, 7.42, 4.66]
    radius: 1.42
- sphere:
    center: [4.4, 3.76, 3.36]
    radius: 1.36
- sphere:
    center: [6.56, 6.47, 3.28]
    radius: 1.05
- sphere:
    center: [3.94, 3.1, 1.83]
    radius: 1.05
- cylinder:
    center: [3.34, 3.77]
    radius: 0.78
    z_min: 0.0
    z_max: 5.34
- cylinder:
    center: [4.46, 7.6]
    radius: 0.57
    z_min: 0.0
    z_max: 5.14
