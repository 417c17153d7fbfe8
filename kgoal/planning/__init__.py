"""From difference to plan (paper III-D): actions, skills, plans, selection, verification."""
