"""One error hierarchy. Every error carries what a person needs to fix the input.

The CLI prints `str(error)` as one sentence on stderr and exits 2; the subclasses exist so that
callers (and tests) can tell a syntax error from a modelling error without parsing messages.
"""

from __future__ import annotations

from pathlib import Path


class KGoalError(Exception):
    """Root of every error kgoal raises on purpose."""

    def __init__(self, message: str, *, file: str | Path | None = None, term: str | None = None):
        self.file = str(file) if file is not None else None
        self.term = term
        self.detail = message
        super().__init__(f"{self.file}: {message}" if self.file else message)


class InputFileError(KGoalError):
    """A file is missing, unreadable or cannot be written."""


class TurtleSyntaxError(KGoalError):
    """A Turtle file does not parse; the message names the line."""

    def __init__(self, message: str, *, file: str | Path, line: int | None = None):
        self.line = line
        super().__init__(message, file=file)


class UnknownTermError(KGoalError):
    """A concept, property or other term is not declared in the ontology."""


class EnvironmentDataError(KGoalError):
    """An environment state breaks the ontology: wrong domain, impossible or malformed value."""


class GoalFormatError(KGoalError):
    """A goal file is not a goal kgoal can read (no kg:Goal, unsupported SHACL, bad bounds)."""


class VariationError(KGoalError):
    """A variation is built from values it cannot hold (NaN bounds, mixed kinds)."""


class UnplannableGoalError(KGoalError):
    """A goal kgoal can check but not yet plan for (relations between parts, counted or universal
    parts, relative bounds): refused with the part named, rather than planned as if that part
    were not there."""


class StoreError(KGoalError):
    """A store could not be reached or opened, refused a request or answered with an error."""


class OwlToolError(KGoalError):
    """An external OWL tool (Java, HermiT, the OWL API) is missing or failed."""


class SkillDefinitionError(KGoalError):
    """A skill in the ontology is described in a way kgoal cannot plan with."""


class PlannerBugError(KGoalError):
    """The planner broke its own promise (a plan that fails its own verification): a bug in
    kgoal, not in the user's files, so the message says so and asks for a report."""

    def __init__(self, message: str):
        super().__init__(f"kgoal bug: {message}; this is not a problem with the environment or the "
                         "goal, please report it with both files")
