"""Emulated vehicles: how a vehicle flies and talks, for tests and checks."""
