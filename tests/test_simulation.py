"""The PyBullet scene: built headless from an environment, and the same state read back."""

from __future__ import annotations

from decimal import Decimal

import pybullet as p
import pytest
from helpers import ENV_NS
from rdflib import URIRef

from kgoal.model.environment import location
from kgoal.model.terms import KG
from kgoal.simulation.scene import SimulationError, build_scene
from kgoal.variations.algebra import location_parts


def test_the_kitchen_stands_still_and_reads_back(knowledge, kitchen):
    with build_scene(kitchen, knowledge) as scene:
        assert p.getConnectionInfo(scene.client)["connectionMethod"] == p.DIRECT
        assert set(scene.bodies) == {URIRef(ENV_NS + n) for n in
                                     ("B", "M", "C1", "C2", "FrontTable", "BackTable")}
        (panda,) = scene.robots.values()
        assert p.getNumJoints(panda, physicsClientId=scene.client) == 12
        scene.settle(1.0)
        back = scene.read_back()
    for iri, node in kitchen.entities.items():
        if iri not in scene.bodies or node.value(KG.location) is None:
            continue
        ref_a, pos_a = location_parts(node.value(KG.location))
        ref_b, pos_b = location_parts(back.entities[iri].value(KG.location))
        assert ref_a == ref_b
        for axis, value in pos_a.items():
            assert abs(pos_b[axis] - value) <= Decimal("0.001"), (iri, axis, pos_b[axis], value)


def test_containers_are_sized_by_their_volume(knowledge, kitchen):
    with build_scene(kitchen, knowledge) as scene:
        bowl, carton = scene.bodies[URIRef(ENV_NS + "B")], scene.bodies[URIRef(ENV_NS + "M")]
    assert bowl.shape == "cylinder" and bowl.size[0] > bowl.size[2]  # a bowl is wide and low
    assert carton.shape == "box" and carton.size[2] > 2 * carton.size[0]  # a carton is tall
    inside = carton.size[0] * carton.size[1] * carton.size[2]
    assert inside == pytest.approx(1.0e-3, rel=0.01)  # holds its 1.0 L


def test_a_reference_outside_the_environment_is_an_error(knowledge, kitchen):
    lost = kitchen.with_value(ENV_NS + "B", KG.location, location("urn:nowhere:Shelf", x=0))
    with pytest.raises(SimulationError, match="Shelf is a reference but not an entity"):
        build_scene(lost, knowledge)


def test_with_particles_containers_are_hollow_and_hold_their_contents_as_spheres(knowledge, kitchen):
    from kgoal.simulation.liquid.particles import PARTICLE_LITRES

    with build_scene(kitchen, knowledge, particles=True) as scene:
        expected = sum(n.value(KG.contentLevel) or 0 for n in kitchen.entities.values())
        assert len(scene.particles) * PARTICLE_LITRES == expected  # 0.8 L: 80 spheres
        scene.settle(0.5)
        back = scene.read_back()
    for iri, node in kitchen.entities.items():
        assert back.entities[iri].value(KG.contentLevel) == node.value(KG.contentLevel), iri


def test_a_body_has_the_friction_its_entity_states(knowledge, kitchen):
    cup, bowl = URIRef(ENV_NS + "C1"), URIRef(ENV_NS + "B")
    slippery = kitchen.with_value(cup, KG.friction, Decimal("0.35"))
    with build_scene(slippery, knowledge) as scene:
        friction = {iri: p.getDynamicsInfo(scene.bodies[iri].body, -1, physicsClientId=scene.client)[1]
                    for iri in (cup, bowl)}
    assert friction[cup] == pytest.approx(0.35) and friction[bowl] == pytest.approx(0.9)  # 0.9: none stated
