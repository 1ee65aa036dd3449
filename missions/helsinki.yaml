# A mission over central Helsinki (OpenStreetMap buildings, ODbL: envs/helsinki/LICENSE.md),
# across the area at 6 m, below most roofs: the path keeps to the streets, 2 m from every wall.
# No home: it defaults to the world's origin (60.1716 N, 24.9443 E, 10 m AMSL).
world: ../envs/helsinki/helsinki.yaml   # relative to this file
takeoff: true
cruise_speed: 5.0                # m/s along the path
hover_speed: 3.0                 # m/s, QGroundControl's hoverSpeed
finish: land                     # land at the goal
firmware: ardupilot
acceptance_radius: 2.0           # m, each waypoint's param2

planner:
  name: baifr                    # BPD-APF-Informed-FARRT*
  seed: 1
  time: 5.0                      # s
  first_solution: true

postprocess:
  prune: true
  smooth: true
  spacing: 10.0                  # m between waypoints
  max_waypoints: 200
  strict: false
