"""Closed-loop simulation: scenarios, the true plant, integrators and results."""
