"""The kg:Scooping executor: the spoon is grasped (as pick-and-place takes an object), dipped into
the source tip first, carried above the target and rolled so its spoonful falls off, as many
times as the amount needs, and put back where it was taken from. The spoon is dirty afterwards
(the skill's side effect, kg:ScoopingDirtiesUtensil), which the state read back says.

What a scoop holds is domain knowledge: the spoon concept's kg:scoopVolume (a tablespoon,
0.015 L), the most specific one its concepts declare. What a scoop moves is the liquid model's
ledger: dipped into an open source, the spoon takes up a spoonful (or what is left), which is in
the hand until it is tipped off; over the target's opening it lands in the target, anywhere else
it falls where the ledger says. A flat spoon cannot scoop spheres, so with the particle model
the skill fails saying so. Besides pick's moments it calls run.moment("dipped") with a spoonful
taken and run.moment("tipping") as it rolls the spoon over the target.
"""

from __future__ import annotations

import math
from decimal import Decimal

from rdflib import URIRef

from kgoal.model.knowledge import Knowledge, short
from kgoal.model.terms import KG
from kgoal.planning.steps import Step
from kgoal.simulation.liquid.flow import FlowModel
from kgoal.simulation.robot import Panda
from kgoal.simulation.scene import Scene
from kgoal.simulation.skills.base import Execution, SkillFailure
from kgoal.simulation.skills.grasping import Hold, check_holding, clear, pick, place, safe_height
from kgoal.simulation.transforms import about_axis, chain, compose, invert, point_in, rotate
from kgoal.world.rotations import IDENTITY, Vector

# the flow model's containers are solid: the tip dips to just above the mouth, where the contents
# are in that model (a spoon into a hollow jar would go lower)
DIP = -0.005  # metres below the source's rim the tip goes (negative: above it)
DIP_TILT = math.radians(55.0)  # the spoon's pitch, tip down, while it dips
TIP_ROLL = math.radians(100.0)  # the roll about the spoon's length that tips a spoonful off
ABOVE_RIM = 0.04  # metres the tip stays above the target's rim while it tips
RISES, RISE = 20, 0.01  # steps (metres each) tried upwards for a tipping pose clear of everything
ABOVE_SOURCE = 0.10  # metres above the rim the tip comes down from
REACHED = 0.01  # metres the tip may stay above where it should dip to
INSIDE = 0.9  # the tip must be within this share of the source's radius of its middle


def scoop(run: Execution, step: Step) -> None:
    scene, panda = run.scene, run.panda
    spoon, source, target, amount = (step.argument(n) for n in ("utensil", "source", "target", "amount"))
    model = scene.liquid
    if not isinstance(model, FlowModel):
        raise SkillFailure(f"a spoon cannot scoop with the {model.name} liquid model (only "
                           f"{FlowModel.name})")
    for iri in (source, target):
        if not scene.is_open(iri):
            raise SkillFailure(f"{short(iri)} is closed, so nothing can be scooped")
    capacity = scoop_volume(run.knowledge, scene, spoon)
    home, _ = scene.world_frame(spoon)
    hold = pick(run, spoon)
    tip, dipped = _dip_pose(scene, panda, spoon, source, hold)
    moved = Decimal(0)
    try:
        while moved < amount:
            taken = _dip(run, spoon, source, tip, hold, dipped, min(capacity, amount - moved))
            if taken == 0:
                raise SkillFailure(f"{short(source)} is empty: {moved} L of {amount} L were scooped")
            landed = _tip_off(run, spoon, target, tip, hold)
            moved += landed
            if landed < taken:
                raise SkillFailure(f"{taken - landed} L of a spoonful missed {short(target)}", lasting=False)
    finally:
        if model.carried.get(spoon):  # a failure with a full spoon: the spoonful falls from it
            model.tip_off(scene, spoon, point_in(panda.tool_pose(), tip), target)
    run.measured[run.step_index] = moved
    place(run, spoon, home, hold)  # put back; where exactly is no effect the skill declares
    panda.go_ready(safe_height(scene))


def scoop_volume(knowledge: Knowledge, scene: Scene, spoon: URIRef) -> Decimal:
    """The litres one scoop takes: kg:scoopVolume of the spoon's most specific concept."""
    for concept in sorted(scene.env.entities[spoon].types):
        for general in knowledge.generalisations(concept):
            value = knowledge.graph.value(general, KG.scoopVolume)
            if value is not None:
                return Decimal(str(value))
    raise SkillFailure(f"no concept of {short(spoon)} declares kg:scoopVolume, so how much one scoop "
                       "takes is unknown")


def _dip_pose(scene: Scene, panda: Panda, spoon: URIRef, source: URIRef, hold: Hold):
    """Which end of the held spoon dips (its tip, in the tool's frame) and the tool orientation
    that pitches that end down into the source, from whichever end the arm reaches."""
    frame = scene.world_frame(spoon)
    depth, height = scene.bodies[spoon].size[1:]
    to_tool = invert(panda.tool_pose())
    above = _above(scene, source, spoon)
    for end in (1, -1):
        tip = point_in(to_tool, point_in(frame, (0.0, end * depth / 2, height)))
        length = rotate(frame[1], (0.0, float(end), 0.0))
        axis = (-length[1], length[0], 0.0)  # up x length: turning about it lowers the tip
        dipped = compose(about_axis(axis, DIP_TILT), hold.orientation)
        down = (above[0], above[1], _rim(scene, source) - DIP)
        if panda.can_follow([(above, hold.orientation), (above, dipped), (down, dipped)], tip):
            return tip, dipped
    raise SkillFailure(f"the Panda cannot dip {short(spoon)} into {short(source)} within its joint limits")


def _dip(run: Execution, spoon: URIRef, source: URIRef, tip: Vector, hold: Hold, dipped,
         litres: Decimal) -> Decimal:
    """One dip: tip down into the source, a spoonful taken up, back up level. Returns the litres."""
    scene, panda = run.scene, run.panda
    above = _above(scene, source, spoon)
    down = (above[0], above[1], _rim(scene, source) - DIP)
    what = f"the mouth of {short(source)}"
    panda.move_to(above, hold.orientation, what, point=tip)
    panda.move_to(above, dipped, what, point=tip)
    panda.move_to(down, dipped, what, point=tip)
    check_holding(run, spoon)
    reached = point_in(panda.tool_pose(), tip)
    mouth = scene.top_centre(source)
    if (math.dist(reached[:2], mouth[:2]) > scene.bodies[source].size[0] / 2 * INSIDE
            or reached[2] > mouth[2] - DIP + REACHED):
        raise SkillFailure(f"{short(spoon)} did not reach into {short(source)}", lasting=False)
    scene.unsimulated[(spoon, KG.isDirty)] = True  # it has touched the contents
    taken = scene.liquid.scoop(scene, source, spoon, litres)
    run.moment("dipped")
    panda.move_to(above, dipped, what, point=tip)
    panda.move_to(above, hold.orientation, what, point=tip)
    return taken


def _tip_off(run: Execution, spoon: URIRef, target: URIRef, tip: Vector, hold: Hold) -> Decimal:
    """Carry the spoonful over the target's opening, roll it off there and level the spoon."""
    scene, panda = run.scene, run.panda
    above = _above(scene, target, spoon)
    length = rotate(hold.orientation, _tool_length(tip))
    rolled = compose(about_axis(length, TIP_ROLL), hold.orientation)
    over = _tipping_point(scene, panda, spoon, target, tip, rolled)
    what = f"the place above {short(target)}"
    panda.move_to(above, hold.orientation, what, point=tip)
    panda.move_to(over, hold.orientation, what, point=tip)
    check_holding(run, spoon)
    panda.move_to(over, rolled, what, point=tip)
    run.moment("tipping")
    landed = scene.liquid.tip_off(scene, spoon, point_in(panda.tool_pose(), tip), target)
    panda.move_to(over, hold.orientation, what, point=tip)
    panda.move_to(above, hold.orientation, what, point=tip)
    return landed


def _tipping_point(scene: Scene, panda: Panda, spoon: URIRef, target: URIRef, tip: Vector,
                   rolled) -> Vector:
    """Over the target's middle, as low as the rolled hand keeps clear of everything there."""
    mouth = scene.top_centre(target)
    for rise in range(RISES):
        point = (mouth[0], mouth[1], mouth[2] + ABOVE_RIM + RISE * rise)
        tool = chain((point, rolled), invert((tip, IDENTITY)))[0]
        if clear(scene, panda, spoon, [(tool, rolled)]):
            return point
    raise SkillFailure(f"the rolled hand cannot keep clear of what stands around {short(target)}")


def _tool_length(tip: Vector) -> Vector:
    """The direction from the grip to the spoon's tip, in the tool's frame (horizontal part)."""
    norm = math.hypot(tip[0], tip[1]) or 1.0
    return (tip[0] / norm, tip[1] / norm, 0.0)


def _rim(scene: Scene, container: URIRef) -> float:
    return scene.top_centre(container)[2]


def _above(scene: Scene, container: URIRef, spoon: URIRef) -> Vector:
    mouth = scene.top_centre(container)
    return (mouth[0], mouth[1], max(safe_height(scene, 0.0, spoon), mouth[2] + ABOVE_SOURCE))
