"""Floor baselines: random actions, the closed fist, the table's centre grasp."""
