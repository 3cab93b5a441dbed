"""Tension distribution: one meaning each of exact, feasible and singular, defined in the
docstring of :mod:`cablesim.tensions.distribute` and kept by every path (Python, the C
loop, ``CableRobot.inverse_dynamics``)."""
