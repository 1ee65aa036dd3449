"""The mission layer: mission items, geodesy, files (.plan, .waypoints) and mission configs.

It knows nothing of planners or trees; it starts from waypoints in local ENU metres.
"""
