# The paper's environment A flown by PX4 with its own acceptance radius (param2 0: NAV_ACC_RAD,
# 10 m), to show the swept corridor's repairs (docs/corners.md).
world: ../envs/A.yaml
firmware: px4
acceptance_radius: 0             # m: each waypoint's param2; 0 lets PX4 use NAV_ACC_RAD
autopilot:
  NAV_ACC_RAD: 10.0              # PX4's default, m
  MPC_XY_CRUISE: 5.0             # m/s
planner: {seed: 1, iterations: 300}
