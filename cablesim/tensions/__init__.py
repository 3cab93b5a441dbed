"""Tension distribution: one meaning each of exact, feasible and singular."""
