"""Execution in PyBullet: scenes built from environment states, skills run by a Panda.

`scene` turns kgoal.world's layout into bodies and reads states back; `robot` is the Panda;
`skills/` holds the executors (a registry by skill IRI), `liquid/` the liquid models (a
registry by name); `run` plans, executes and verifies; `trace` and `recording` say what
happened; `render` draws scripted demonstrations with perception's camera and markers (test
data for kgoal.perception). Poses that go back into PyBullet are composed by `transforms`.
"""
