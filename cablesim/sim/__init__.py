"""The plant, the scenario a robot file describes, and the simulator."""
