"""The simulation: the hand, the arm, the compiled world and its sensors, readouts,
the observation assembly, rest poses on the table, rendering and MuJoCo's warnings."""
