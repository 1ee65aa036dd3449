# A random paper-like world (seed 1001): the paper's 10 m cube, start and goal,
# seven spheres and two cylinders placed at random, the straight start-goal line blocked.
# For checking that the planners' figures hold beyond the bundled A, B and C.
name: paper-like-1
bounds:
  min: [0, 0, 0]
  max: [10, 10, 10]
start: [0, 0, 2]
goal: [10, 10, 5]
safety_margin: 0.0
obstacles:
- sphere:
    center: [5.79, 1.61, 2.81]
    radius: 1.4
- sphere:
    center: [2.03, 2.91, 5.91]
    radius: 0.87
- sphere:
    center: [2.57, 2.76, 2.42]
    radius: 1.49
- sphere:
    center: [6.86, 3.27, 4.93]
    radius: 0.95
- sphere:
    center: [4.02, 7.89, 1.94]
    radius: 0.94
- sphere:
    center: [3.36, 8.19, 6.99]
    radius: 0.88
- sphere:
    center: [7.72, 4.16, 3.8]
    radius: 0.85
- cylinder:
    center: [4.09, 8.34]
    radius: 0.62
    z_min: 0.0
    z_max: 6.13
- cylinder:
    center: [4.22, 1.82]
    radius: 0.61
    z_min: 0.0
    z_max: 5.37
