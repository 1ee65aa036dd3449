# A demo mission: the paper's environment A (10 m cube) flown from ArduPilot SITL's home.
# Fly it in SITL: plan it, then upload to tcp:127.0.0.1:5760.
world: ../envs/A.yaml            # relative to this file
home: {lat: -35.363261, lon: 149.165230, alt: 584.0}   # ArduPilot SITL's default; alt AMSL, m
takeoff: true
takeoff_alt: 2.0                 # m above home: the start's height in A
cruise_speed: 2.0                # m/s along the path: slow, it is a 10 m world
hover_speed: 1.0                 # m/s, QGroundControl's hoverSpeed
finish: land                     # land at the goal
firmware: ardupilot
acceptance_radius: 0.5           # m, each waypoint's param2

planner:
  name: baifr                    # BPD-APF-Informed-FARRT*
  seed: 1
  iterations: 3000
  time: 2.0                      # s
  first_solution: false
  params: {}

postprocess:
  prune: true
  smooth: true
  spacing: 1.0                   # m between waypoints
  max_waypoints: 100
  adaptive: false
  strict: true
