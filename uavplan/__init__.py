"""uavplan: plan collision-free UAV paths with the fused RRT* family and fly them as missions."""

__version__ = "0.1.0"
