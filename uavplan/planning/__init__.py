"""Path planners: the RRT* family composed of independent strategies."""
