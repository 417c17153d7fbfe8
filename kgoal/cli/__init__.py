"""The `kgoal` command: one module per command, shared options declared once (`options`)."""

from kgoal.cli.app import main

__all__ = ["main"]
