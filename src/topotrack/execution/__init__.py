"""Execution: perceptual schemas and the motor-schema controller (thesis 3.5, 4.6)."""
