"""The CLI commands, one module each; uavplan.cli assembles them."""
