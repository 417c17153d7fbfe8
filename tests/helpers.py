"""Paths of the bundled examples and a helper to run the CLI in-process."""

from __future__ import annotations

import contextlib
import io
import socket
from pathlib import Path

from kgoal.cli import main

ROOT = Path(__file__).resolve().parent.parent
KITCHEN = ROOT / "examples" / "kitchen"
KITCHEN_ENV = KITCHEN / "kitchen.ttl"
GOALS = KITCHEN / "goals"
DATA = Path(__file__).resolve().parent / "data"
ENV_NS = "https://w3id.org/kgoal/examples/kitchen#"


def run_cli(*argv) -> tuple[int, str, str]:
    """Run `kgoal ARGV` in this process; returns (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


def free_port() -> int:
    """A loopback port nothing listens on (for a server a test starts)."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def person_moves(moment: str, entity, offset=(0.0, 0.0, 0.0), to=None, orientation=None):
    """A disturbance: at the skill's named moment, once, a person moves the entity's body by
    `offset` (or to the world position `to`, keeping its height), optionally turning it."""
    import pybullet as p

    done = []

    def disturb(name: str, execution) -> None:
        if name != moment or done:
            return
        done.append(True)
        scene = execution.scene
        body = scene.bodies[entity].body
        position, turned = p.getBasePositionAndOrientation(body, physicsClientId=scene.client)
        moved = tuple(a + b for a, b in zip(position, offset, strict=True))
        where = (to[0], to[1], position[2]) if to else moved
        p.resetBasePositionAndOrientation(body, where, orientation or turned, physicsClientId=scene.client)

    return disturb
