"""Where things are and how big they are, without a simulator: rotations and rigid frames
(`rotations`, `frames`, by scipy's Rotation) and every entity's frame and solid shape as an
environment describes it (`layout`). The simulator builds its bodies from the layout (composing
frames with PyBullet's own transforms, see kgoal.simulation.transforms) and perception reads
sizes and furniture frames from it; neither needs the other."""
