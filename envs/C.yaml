# Environment C, after the paper's section 5.3 (Table 4): a complex world, dense in the centre,
# sparse in the lower-left and upper-right corners, with spheres, cylinders and boxes. The
# straight start-goal line is blocked several times over.
name: C
bounds: {min: [0, 0, 0], max: [10, 10, 10]}
start: [0, 0, 2]
goal: [10, 10, 5]
safety_margin: 0.0
obstacles:
  - sphere:   {center: [5.0, 5.0, 3.6], radius: 1.1}
  - sphere:   {center: [3.4, 3.6, 2.9], radius: 0.8}
  - sphere:   {center: [6.6, 6.3, 4.3], radius: 0.8}
  - sphere:   {center: [4.0, 6.2, 5.6], radius: 0.9}
  - sphere:   {center: [6.2, 3.8, 1.8], radius: 0.9}
  - sphere:   {center: [5.4, 4.2, 6.4], radius: 0.7}
  - cylinder: {center: [3.6, 5.0], radius: 0.5, z_min: 0, z_max: 8}
  - cylinder: {center: [5.6, 6.8], radius: 0.55, z_min: 0, z_max: 6}
  - cylinder: {center: [6.8, 5.0], radius: 0.5, z_min: 0, z_max: 7}
  - cylinder: {center: [4.6, 3.0], radius: 0.45, z_min: 1, z_max: 9}
  - box:      {min: [1.9, 1.6, 1.0], max: [2.5, 2.4, 3.6]}
  - box:      {min: [7.6, 7.4, 3.0], max: [8.2, 8.3, 6.0]}
  - box:      {min: [4.4, 5.6, 0.0], max: [5.2, 6.2, 2.5]}
  - box:      {min: [5.8, 2.4, 4.0], max: [6.6, 3.2, 7.5]}
  - box:      {min: [2.6, 6.8, 1.5], max: [3.4, 7.6, 4.5]}
