"""Execution in PyBullet: scenes built from environment states, skills run by a Panda."""
