"""`kgoal import bddl`: BEHAVIOR-1K activities as kgoal files, checked against BDDL's own meaning.

A fixed sample of 50 activities (random.Random(18).sample of the 1,016 names, sorted) goes
through the importer; each expressed goal is checked on the :init scene and on the scene in
which every goal literal was made true, by pyshacl and, where kgoal reads the goal, by kgoal:
both must give BDDL's verdict, and the goal scene must meet the goal. The files come from the
installed bddl package (no network). benchmarks/bddl_coverage.py runs all 1,016.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from rdflib import Graph

pytest.importorskip("bddl")

from kgoal.check.bddl import Outcome, check_activity  # noqa: E402
from kgoal.cli.app import main  # noqa: E402
from kgoal.rdf.bddl.problem import parse_problem  # noqa: E402
from kgoal.rdf.bddl.sexpr import NotExpressible  # noqa: E402
from kgoal.rdf.bddl.synsets import activity_files, bddl_data  # noqa: E402

SAMPLE = [
    "clean_a_knife_block", "clean_a_loofah_or_natural_sponge", "clean_baking_sheets", "clean_brass",
    "clean_clear_plastic", "clean_copper_mugs", "clean_flip_flops", "clean_garden_gloves", "clean_gold",
    "clean_gourds", "clean_nickel", "clean_rubber_bathmats", "clean_sheets", "clean_silver_coins",
    "clean_the_interior_of_your_car", "clean_vintage_stereo_equipment", "cleaning_fishing_gear",
    "cleaning_garden_path", "cleaning_the_yard", "clearing_food_from_table_into_fridge", "cook_carrots",
    "fertilize_a_lawn", "filling_the_bird_feeder", "getting_organized_for_work", "hang_icicle_lights",
    "hanging_clothes", "installing_a_fax_machine", "laying_clothes_out", "make_chicken_curry",
    "make_pizza_sauce", "opening_windows", "pack_your_gym_bag", "packing_bags_or_suitcase",
    "painting_house_exterior", "polish_wood_floors", "prepare_sea_salt_soak",
    "putting_away_purchased_clothes", "putting_birdseed_in_cage", "putting_up_Christmas_decorations_inside",
    "removing_ice_from_walkways", "removing_lint_from_dryer", "set_up_a_hot_dog_bar",
    "sorting_household_items", "spray_stucco", "store_baby_clothes", "store_brownies", "store_honey",
    "unloading_groceries", "unpacking_recreational_vehicle_for_trip", "wash_fruit_and_vegetables",
]


def problem_file(name: str) -> Path:
    return bddl_data() / "activity_definitions" / name / "problem0.bddl"


def test_the_package_ships_all_activities():
    assert len(activity_files()) == 1016


@pytest.fixture(scope="module")
def sample():
    return {name: check_activity(problem_file(name)) for name in SAMPLE}


def test_most_of_the_sample_is_expressed(sample):
    expressed = [n for n, r in sample.items() if r.outcome is Outcome.EXPRESSED]
    assert len(expressed) >= 40, sorted(set(SAMPLE) - set(expressed))


@pytest.mark.parametrize("name", SAMPLE)
def test_sample_activity(sample, name):
    result = sample[name]
    if result.outcome is not Outcome.EXPRESSED:
        assert "not expressible" in result.message or result.outcome is Outcome.MALFORMED
        assert str(problem_file(name)) in result.message and " line " in result.message
        return
    assert result.init.pyshacl == result.init.bddl, "pyshacl disagrees with BDDL on :init"
    assert result.witness.bddl, "the scene with every goal literal made true misses the goal"
    assert result.witness.pyshacl, "pyshacl finds the goal scene outside the goal"
    if result.kgoal_reads:
        assert result.init.kgoal == result.init.bddl and result.witness.kgoal, "kgoal disagrees"


def test_kgoal_reads_and_checks_every_expressed_goal_of_the_sample(sample):
    """kgoal's own reader takes every goal of the sample the importer expresses, and its
    verdicts are BDDL's (test_sample_activity); the coverage benchmark counts the few forms it
    still refuses over all 1,016."""
    expressed = [n for n, r in sample.items() if r.outcome is Outcome.EXPRESSED]
    unread = {n: sample[n].kgoal_refusal for n in expressed if not sample[n].kgoal_reads}
    assert not unread
    assert all(sample[n].init.kgoal is not None for n in expressed)


# --- the command -----------------------------------------------------------------------------------


def run_cli(capsys, *argv) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_import_writes_three_files_kgoal_checks(tmp_path, capsys):
    out = tmp_path / "bag"
    code, text, _ = run_cli(capsys, "import", "bddl", str(problem_file("buy_alcohol")), "-o", str(out))
    assert code == 0, text
    assert sorted(p.name for p in out.iterdir()) == ["goal.ttl", "init.ttl", "synsets.ttl"]
    module = Graph().parse(out / "synsets.ttl")
    assert any("owl#imports" in str(p) for _, p, _ in module)
    code, text, _ = run_cli(capsys, "check", str(out / "init.ttl"), str(out / "goal.ttl"),
                            "--ontology", str(out / "synsets.ttl"))
    assert code == 1 and "NOT SATISFIED" in text  # the bottles are not yet on the checkout


def test_the_module_is_owl2_dl_and_consistent(tmp_path, capsys):
    """A module with substances, containers and kgoal-aligned synsets (HermiT, OWL API)."""
    from kgoal.rdf.owl_checks import check_modules

    out = tmp_path / "soak"
    assert run_cli(capsys, "import", "bddl", str(problem_file("make_chicken_curry")), "-o", str(out))[0] == 0
    report = check_modules([out / "synsets.ttl"])
    assert report.sound, (report.violations, report.reasoned)


HEAD = "(define (problem p) (:domain omnigibson)\n"
BAD = {
    "malformed": (HEAD + " (:objects cup.n.01_1 - cup.n.01)\n (:init (ontop cup.n.01_1 cup.n.01_1)\n"
                  " (:goal (cooked ?cup.n.01_1)))", "the '(' at line 1 is never closed"),
    "unknown predicate": (HEAD + " (:objects cup.n.01_1 - cup.n.01)\n (:init)\n"
                          " (:goal (sparkling ?cup.n.01_1)))",
                          "unknown predicate sparkling at line 4"),
    "object without a type": (HEAD + " (:objects cup.n.01_1)\n (:init)\n (:goal (cooked ?cup.n.01_1)))",
                              "cup.n.01_1 has no type"),
    "unsupported construct": (
        HEAD + " (:objects cup.n.01_1 - cup.n.01 plate.n.04_1 - plate.n.04)\n (:init)\n"
        " (:goal (and (cooked ?cup.n.01_1)\n   (forall (?plate.n.04 - plate.n.04)\n"
        "     (forall (?cup.n.01 - cup.n.01) (ontop ?cup.n.01 ?plate.n.04))))))",
        "(forall ...) at goal line 6 is not expressible"),
    "nested too deep": (HEAD + " (:objects cup.n.01_1 - cup.n.01)\n (:init)\n (:goal "
                        + "(not " * 3000 + "(cooked ?cup.n.01_1)" + ")" * 3001 + ")",
                        "lists nest more than 64 deep at line 4"),
    "a count of 0": (HEAD + " (:objects cup.n.01_1 - cup.n.01)\n (:init)\n"
                     " (:goal (forn (0) (?cup.n.01 - cup.n.01) (cooked ?cup.n.01))))",
                     "the count 0 asks for nothing"),
    "a count too large": (HEAD + " (:objects cup.n.01_1 - cup.n.01)\n (:init)\n"
                          " (:goal (forn (1000000000000000000000) (?cup.n.01 - cup.n.01)"
                          " (cooked ?cup.n.01))))",
                          "the count 1000000000000000000000 is too large"),
    "an empty goal": (HEAD + " (:objects cup.n.01_1 - cup.n.01)\n (:init)\n (:goal (and)))",
                      "(and ...) at goal line 4 is not expressible: it asks for nothing"),
    "an init whose locations loop": (
        HEAD + " (:objects cup.n.01_1 - cup.n.01 plate.n.04_1 - plate.n.04)\n"
        " (:init (ontop cup.n.01_1 plate.n.04_1)\n (inside plate.n.04_1 cup.n.01_1))\n"
        " (:goal (cooked ?cup.n.01_1)))",
        "its locations loop (cup.n.01_1 -> plate.n.04_1 -> cup.n.01_1)"),
    "an object on itself in the init": (
        HEAD + " (:objects cup.n.01_1 - cup.n.01)\n (:init (ontop cup.n.01_1 cup.n.01_1))\n"
        " (:goal (cooked ?cup.n.01_1)))", "(cup.n.01_1 relative to itself)"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_is_one_sentence_naming_file_line_and_construct(tmp_path, capsys, case):
    text, expected = BAD[case]
    problem = tmp_path / "problem.bddl"
    problem.write_text(text)
    out = tmp_path / "out"
    code, _, err = run_cli(capsys, "import", "bddl", str(problem), "-o", str(out))
    assert code == 2
    assert err.startswith(f"kgoal: {problem}: ") and expected in err and err.count("\n") == 1, err
    assert not out.exists() or not any(out.iterdir())  # nothing written


def test_two_sacks_that_may_be_one_and_hold_named_objects_are_refused_not_approximated():
    """Each sack is a part the egg's or the apple's location names (spec 6); one sack may be
    both, and shared parts have no one matched entity to name, so the goal is refused."""
    text = (HEAD + " (:objects sack.n.01_1 sack.n.01_2 - sack.n.01 "
            "egg.n.02_1 - egg.n.02 apple.n.01_1 - apple.n.01)\n (:init)\n (:goal (and\n"
            "  (exists (?sack.n.01 - sack.n.01) (and (open ?sack.n.01) (inside ?egg.n.02_1 ?sack.n.01)))\n"
            "  (exists (?sack.n.01 - sack.n.01)\n"
            "    (and (open ?sack.n.01) (inside ?apple.n.01_1 ?sack.n.01))))))")
    from kgoal.rdf.bddl.importer import import_parsed

    with pytest.raises(NotExpressible) as refused:
        import_parsed(parse_problem(text, "p.bddl"))
    assert "(exists ...) at goal line 6" in str(refused.value)
    assert "only distinct parts have" in str(refused.value)


def test_two_sacks_that_may_be_one_say_parts_may_share():
    """Two `exists` one sack may meet: BDDL lets one open, folded sack be both, so the goal says
    kg:partsMayShare and kgoal, like pyshacl, accepts it (kgoal refused the goal before
    kg:partsMayShare; with distinct parts it would say no)."""
    text = (HEAD + " (:objects sack.n.01_1 sack.n.01_2 - sack.n.01 floor.n.01_1 - floor.n.01)\n"
            " (:init (open sack.n.01_1) (folded sack.n.01_1)"
            " (ontop sack.n.01_1 floor.n.01_1) (ontop sack.n.01_2 floor.n.01_1))\n (:goal (and\n"
            "  (exists (?sack.n.01 - sack.n.01) (open ?sack.n.01))\n"
            "  (exists (?sack.n.01 - sack.n.01) (folded ?sack.n.01)))))")
    from rdflib import Literal

    from kgoal.check.bddl import _base, _verdicts
    from kgoal.model.knowledge import Knowledge
    from kgoal.model.terms import KG
    from kgoal.rdf.bddl.importer import import_parsed
    from kgoal.rdf.bddl.semantics import holds
    from kgoal.rdf.goals import goal_from_graph

    activity = import_parsed(parse_problem(text, "p.bddl"))
    assert (activity.goal.goal, KG.partsMayShare, Literal(True)) in activity.goal.graph
    knowledge = Knowledge(_base() + activity.module, canonical_terms=True)
    doc = goal_from_graph(activity.goal.graph, knowledge)
    assert doc.goal.shared
    terms = activity.terms
    assert holds(terms, activity.init_scene, terms.problem.goal)
    verdicts = _verdicts(activity, activity.init, True, knowledge, doc)
    assert (verdicts.pyshacl, verdicts.kgoal) == (True, True)


def test_a_goal_no_state_of_kgoals_model_was_found_for_is_said(tmp_path, capsys):
    """cook_eggplant puts one feta on both eggplant halves, which BDDL allows and one location
    per entity does not: the import says so; buy_alcohol's goal scene meets its goal, no note."""
    code, text, _ = run_cli(capsys, "import", "bddl", str(problem_file("cook_eggplant")), "-o",
                            str(tmp_path / "egg"))
    assert code == 0 and "note: making each goal literal true in turn reached no state" in text
    code, text, _ = run_cli(capsys, "import", "bddl", str(problem_file("buy_alcohol")), "-o",
                            str(tmp_path / "bag"))
    assert code == 0 and "note:" not in text


def test_a_witness_puts_no_object_relative_to_itself():
    """`(exists ?b (ontop ?b ?bread_1))`: the witness chooses another slice than bread_1 itself,
    which kgoal's model (and BEHAVIOR's) cannot place on itself."""
    text = (HEAD + " (:objects bread.n.01_1 bread.n.01_2 - bread.n.01 floor.n.01_1 - floor.n.01)\n"
            " (:init (ontop bread.n.01_1 floor.n.01_1) (ontop bread.n.01_2 floor.n.01_1))\n"
            " (:goal (exists (?bread.n.01 - bread.n.01) (ontop ?bread.n.01 ?bread.n.01_1))))")
    from kgoal.rdf.bddl.importer import import_parsed

    activity = import_parsed(parse_problem(text, "p.bddl"))
    assert activity.goal_scene_found and not activity.goal_scene.self_related()
    assert ("ontop", "bread.n.01_2", "bread.n.01_1") in activity.goal_scene.true
