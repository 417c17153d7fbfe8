"""The `kgoal` command: one module per verb, shared options declared once."""

from kgoal.cli.app import main

__all__ = ["main"]
