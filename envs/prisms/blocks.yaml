# A city block of prisms: non-convex footprints (L and U), a courtyard, a rotated slab, and
# towers above the 30 m ceiling (they become fence exclusion polygons). Metres, local ENU.
name: blocks
bounds: {min: [-10, -10, 0], max: [110, 70, 30]}
start: [-5, -5, 3]
goal: [105, 65, 12]
safety_margin: 1.0
obstacles:
  - prism: {footprint: [[0, 0], [20, 0], [20, 8], [8, 8], [8, 20], [0, 20]], z_min: 0, z_max: 15}
  - prism: {footprint: [[40, 0], [60, 0], [60, 20], [40, 20]], holes: [[[45, 5], [55, 5], [55, 15], [45, 15]]], z_min: 0, z_max: 9}
  - prism: {footprint: [[75, 2], [95, 2], [95, 22], [89, 22], [89, 8], [81, 8], [81, 22], [75, 22]], z_min: 0, z_max: 40}
  - prism: {footprint: [[22, 30], [36, 44], [31, 49], [17, 35]], z_min: 0, z_max: 24}
  - prism: {footprint: [[0, 40], [10, 40], [10, 62], [0, 62]], z_min: 0, z_max: 35}
  - prism: {footprint: [[48, 34], [66, 30], [70, 48], [52, 52]], z_min: 0, z_max: 40}
  - prism: {footprint: [[80, 36], [100, 36], [100, 56], [80, 56]], holes: [[[85, 41], [95, 41], [95, 51], [85, 51]]], z_min: 0, z_max: 18}
