"""Tracks: each entity's pose over time, smoothed, with the gaps where it was not seen.

A frame in which an entity's tag is occluded or out of view simply adds no sample; a gap longer
than `MAX_GAP` splits what is known about the entity (nothing is interpolated across it).
Positions are smoothed by a running median (robust to a single bad detection), orientations
by the sign-aligned mean of the same window. Rests are the stretches where the entity hardly
moves: where it was before and after a demonstration, and where it was put down.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from rdflib import URIRef

from kgoal.world.rotations import Quaternion, Vector, mean, tilt

MAX_GAP = 0.5  # seconds without a detection before the track is taken as broken
REST_SPEED = 0.03  # m/s: slower than this counts as resting
REST_SECONDS = 0.5


@dataclass(frozen=True)
class Sample:
    time: float
    position: Vector
    orientation: Quaternion


@dataclass(frozen=True)
class Rest:
    start: float
    end: float
    position: Vector
    orientation: Quaternion


@dataclass
class Track:
    entity: URIRef
    samples: list[Sample] = field(default_factory=list)

    def smoothed(self, window: int = 5) -> Track:
        half = window // 2
        out = []
        for i, sample in enumerate(self.samples):
            near = [s for s in self.samples[max(0, i - half):i + half + 1]
                    if abs(s.time - sample.time) <= MAX_GAP]
            position = tuple(float(np.median([s.position[k] for s in near])) for k in range(3))
            out.append(Sample(sample.time, position, mean([s.orientation for s in near])))
        return Track(self.entity, out)

    def at(self, time: float) -> tuple[Vector, Quaternion] | None:
        """The pose sampled nearest `time`, or None when no sample lies within MAX_GAP of it."""
        if not self.samples:
            return None
        nearest = min(self.samples, key=lambda s: abs(s.time - time))
        if abs(nearest.time - time) > MAX_GAP:
            return None
        return nearest.position, nearest.orientation

    def tilt(self, sample: Sample) -> float:
        """Degrees between the entity's up axis and the world's."""
        return math.degrees(tilt(sample.orientation))

    def rests(self) -> list[Rest]:
        """Stretches of at least REST_SECONDS slower than REST_SPEED, in time order."""
        rests, run = [], []
        for previous, sample in zip(self.samples, self.samples[1:], strict=False):
            dt = sample.time - previous.time
            still = 0 < dt <= MAX_GAP and math.dist(sample.position, previous.position) / dt < REST_SPEED
            if still:
                run = run or [previous]
                run.append(sample)
                continue
            if run:
                rests.append(run)
            run = []
        if run:
            rests.append(run)
        return [_rest(r) for r in rests if r[-1].time - r[0].time >= REST_SECONDS]


def _rest(samples: list[Sample]) -> Rest:
    position = tuple(float(np.median([s.position[k] for s in samples])) for k in range(3))
    return Rest(samples[0].time, samples[-1].time, position,
                mean([s.orientation for s in samples]))
