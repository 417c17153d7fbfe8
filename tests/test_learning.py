"""Learning a goal from one demonstration: the paper's example, question counts, both modes."""

from __future__ import annotations

import io

import pytest
from helpers import ROOT, run_cli

from kgoal.check.comparison import describe
from kgoal.check.difference import difference
from kgoal.check.verdict import check
from kgoal.model.terms import KG
from kgoal.planning.experiment import kitchen as experiment_kitchen
from kgoal.planning.planner import PlanStatus, plan
from kgoal.rdf.environment_file import read_environment
from kgoal.rdf.goals import read_goal
from kgoal.variations.algebra import ConceptVariation, Fixed, closed

DEMOS = ROOT / "examples" / "demonstrations"


def learn_demo(tmp_path, name, *extra):
    out = tmp_path / f"{name}.ttl"
    code, stdout, stderr = run_cli("learn", DEMOS / name / "before.ttl", DEMOS / name / "after.ttl",
                                   "--answers", DEMOS / name / "answers.yaml", "-o", out, *extra)
    return code, stdout, stderr, out


def test_the_papers_pouring_example(tmp_path, knowledge):
    code, out, err, goal_file = learn_demo(tmp_path, "pour")
    assert code == 0 and err == ""
    # the paper needs 10 questions; kgoal asks 5 and says what it assumed instead
    assert out.startswith("asked 5 questions: kind.B.contentLevel, lower.B.contentLevel, "
                          "upper.B.contentLevel, another.B.contentLevel, concept.B")
    assert "assumed entities: only B is relevant (M only contentLevel 0.60 → 0.40" in out
    assert "moved 0.010 m: assumed incidental" in out
    doc = read_goal(goal_file, knowledge)
    (bowl,) = doc.goal.instance_variations
    assert bowl.concept == ConceptVariation(KG.LiquidContainer)
    assert [(p.path, p.variation) for p in bowl.properties] == [((KG.contentLevel,), closed("0.28", "0.32"))]
    assert "B's contentLevel: contentLevel 0.10 → 0.30" in goal_file.read_text()
    before = read_environment(DEMOS / "pour" / "before.ttl", knowledge)
    after = read_environment(DEMOS / "pour" / "after.ttl", knowledge)
    assert check(after, doc, knowledge).satisfied
    assert not check(before, doc, knowledge).satisfied
    # and it plans on a different kitchen
    other = experiment_kitchen("enough", knowledge)
    result = plan(other, doc, knowledge)
    assert result.status is PlanStatus.PLANNED and result.verified and len(result.steps) == 1


@pytest.mark.parametrize("name, asked", [("pour", 5), ("move", 3), ("open", 1)])
def test_question_counts(tmp_path, knowledge, name, asked):
    code, out, _, goal_file = learn_demo(tmp_path, name)
    assert code == 0 and out.startswith(f"asked {asked} question")
    doc = read_goal(goal_file, knowledge)
    assert check(read_environment(DEMOS / name / "after.ttl", knowledge), doc, knowledge).satisfied
    assert not check(read_environment(DEMOS / name / "before.ttl", knowledge), doc, knowledge).satisfied


def test_ask_all_asks_what_was_assumed(tmp_path):
    answers = tmp_path / "a.yaml"
    answers.write_text((DEMOS / "pour" / "answers.yaml").read_text()
                       + "entities: [B]\nproperties.B: [contentLevel]\n")
    code, _, err, _ = learn_demo(tmp_path, "pour", "--ask-all")
    assert code == 2 and "no answer for question entities" in err
    code, out, err = run_cli("learn", DEMOS / "pour" / "before.ttl", DEMOS / "pour" / "after.ttl",
                             "--answers", answers, "--ask-all", "-o", tmp_path / "g.ttl")
    assert code == 0 and out.startswith("asked 7 questions") and "assumed" not in out


def test_an_assumption_is_overridden_by_answering_it(tmp_path, knowledge):
    answers = tmp_path / "a.yaml"
    answers.write_text((DEMOS / "pour" / "answers.yaml").read_text() + "entities: [B, M]\n"
                       "properties.M: [isOpen]\nconcept.M: this\n")
    code, out, err = run_cli("learn", DEMOS / "pour" / "before.ttl", DEMOS / "pour" / "after.ttl",
                             "--answers", answers, "-o", tmp_path / "g.ttl")
    assert code == 0, err
    doc = read_goal(tmp_path / "g.ttl", knowledge)
    assert len(doc.goal.instance_variations) == 2


def test_a_union_from_another_range(tmp_path, knowledge):
    answers = tmp_path / "a.yaml"
    answers.write_text("kind.B.contentLevel: closed\nlower.B.contentLevel: 0.28\n"
                       "upper.B.contentLevel: 0.32\nanother.B.contentLevel: yes\n"
                       "kind.B.contentLevel.2: right-open\nlower.B.contentLevel.2: 0.45\n"
                       "upper.B.contentLevel.2: 0.5\nanother.B.contentLevel.2: no\nconcept.B: Bowl\n")
    code, out, err = run_cli("learn", DEMOS / "pour" / "before.ttl", DEMOS / "pour" / "after.ttl",
                             "--answers", answers, "-o", tmp_path / "g.ttl")
    assert code == 0, err
    (bowl,) = read_goal(tmp_path / "g.ttl", knowledge).goal.instance_variations
    assert describe(bowl.properties[0].variation) == "[0.28, 0.32] ∪ [0.45, 0.5)"


def test_interactive_mode(tmp_path, monkeypatch):
    # two assumptions kept with Enter; kind: ? then an invalid answer then the default;
    # bounds: defaults; another: no; concept: 3
    monkeypatch.setattr("sys.stdin", io.StringIO("\n\n?\nsquare\n\n\n\nno\n3\n"))
    out_file = tmp_path / "g.ttl"
    code, out, err = run_cli("learn", DEMOS / "pour" / "before.ttl", DEMOS / "pour" / "after.ttl",
                             "-o", out_file)
    assert code == 0, err
    assert "kind.B.contentLevel [closed]:" in out and "1. closed interval [a, b] [closed]" in out
    assert "Answer one of closed, fixed" in out  # the help
    assert "'square' is not allowed; answer one of closed" in out  # re-asked
    assert "lower.B.contentLevel [0.28]:" in out and "upper.B.contentLevel [0.32]:" in out
    assert "3. any liquid container" in out
    assert "sh:class kg:LiquidContainer" in out_file.read_text()
    # each assumption is shown before the question it replaces would have been asked
    assert out.index("assumed entities: only B is relevant") < out.index("assumed properties.B") \
        < out.index("kind.B.contentLevel [closed]:")


def test_interactive_assumption_changed(tmp_path, monkeypatch, knowledge):
    # c at the entities assumption asks the question: B and M; B's properties assumption kept;
    # every other question by default, but M is this very entity (choice 1)
    monkeypatch.setattr("sys.stdin", io.StringIO("c\nB M\n" + "\n" * 11 + "1\n"))
    out_file = tmp_path / "g.ttl"
    code, out, err = run_cli("learn", DEMOS / "pour" / "before.ttl", DEMOS / "pour" / "after.ttl",
                             "-o", out_file)
    assert code == 0, err
    summary = out[out.index("asked 12 questions: entities, "):]
    assert "entities [B]:" in out and "assumed entities" not in summary
    assert "assumed properties.B: only contentLevel matters" in summary
    variations = read_goal(out_file, knowledge).goal.instance_variations
    assert len(variations) == 2 and any(v.entity is not None for v in variations)


@pytest.mark.parametrize("answers, concept", [
    ("concept.B: exactly-Bowl\n", ConceptVariation(KG.Bowl, include_subconcepts=False)),
    ("concept.B: several\nconcepts.B: [Bowl, Cup]\nsubconcepts.B: no\n",
     ConceptVariation((KG.Bowl, KG.Cup), include_subconcepts=False)),
    ("concept.B: several\nconcepts.B: [Bowl, Mug]\nsubconcepts.B: yes\n",
     ConceptVariation((KG.Bowl, KG.Mug), include_subconcepts=True)),
], ids=["exactly", "set", "set with subconcepts"])
def test_every_concept_variation_is_offered(tmp_path, knowledge, answers, concept):
    file = tmp_path / "a.yaml"
    kept = [line for line in (DEMOS / "pour" / "answers.yaml").read_text().splitlines()
            if not line.startswith("concept.B")]
    file.write_text("\n".join(kept) + "\n" + answers)
    code, out, err = run_cli("learn", DEMOS / "pour" / "before.ttl", DEMOS / "pour" / "after.ttl",
                             "--answers", file, "-o", tmp_path / "g.ttl")
    assert code == 0, err
    doc = read_goal(tmp_path / "g.ttl", knowledge)
    (bowl,) = doc.goal.instance_variations
    assert bowl.concept == concept
    assert check(read_environment(DEMOS / "pour" / "after.ttl", knowledge), doc, knowledge).satisfied


@pytest.mark.parametrize("typed", ["q\n", ""], ids=["q", "end of input"])
def test_interactive_abort_writes_nothing(tmp_path, monkeypatch, typed):
    monkeypatch.setattr("sys.stdin", io.StringIO(typed))
    out_file = tmp_path / "g.ttl"
    code, _, err = run_cli("learn", DEMOS / "pour" / "before.ttl", DEMOS / "pour" / "after.ttl",
                           "-o", out_file)
    assert code == 2 and "aborted" in err and not out_file.exists()


@pytest.mark.parametrize("text, words", [
    ("kind.B.contentLevel: closed\nlower.B.contentLevel: 0.28\nupper.B.contentLevel: 0.32\n"
     "another.B.contentLevel: no\nconcept.B: LiquidContainer\ncolour.B: red\n",
     "unknown question id colour.B"),
    ("kind.B.contentLevel: square\n", "'square' is not allowed; answer one of closed, fixed"),
    ("kind.B.contentLevel: closed\nlower.B.contentLevel: lots\n", "'lots' is not a number"),
    ("kind.B.contentLevel: closed\n", "no answer for question lower.B.contentLevel"),
    ("- just a list\n", "must map question ids to answers"),
    ("kind.B.contentLevel: closed\nlower.B.contentLevel: 0.35\nupper.B.contentLevel: 0.3\n"
     "another.B.contentLevel: no\n", "[0.35, 0.3] is empty, so no state could meet the goal"),
    ("kind.B.contentLevel: at-most\nupper.B.contentLevel: -0.1\n"
     "another.B.contentLevel: no\n",
     "holds no value contentLevel can have (it is never negative)"),
])
def test_bad_answers_fail_loudly(tmp_path, text, words):
    answers = tmp_path / "a.yaml"
    answers.write_text(text)
    out_file = tmp_path / "g.ttl"
    code, out, err = run_cli("learn", DEMOS / "pour" / "before.ttl", DEMOS / "pour" / "after.ttl",
                             "--answers", answers, "-o", out_file)
    assert code == 2 and words in err and err.count("\n") == 1
    assert not out_file.exists()


def test_a_range_that_leaves_out_the_demonstration_is_noted(tmp_path, knowledge):
    answers = tmp_path / "a.yaml"
    answers.write_text("kind.B.contentLevel: closed\nlower.B.contentLevel: 0.25\n"
                       "upper.B.contentLevel: 0.26\n")
    code, out, err = run_cli("learn", DEMOS / "pour" / "before.ttl", DEMOS / "pour" / "after.ttl",
                             "--answers", answers, "--defaults", "-o", tmp_path / "g.ttl")
    assert code == 0, err
    (note,) = [line for line in out.splitlines() if line.startswith("note: ")]
    assert "B's contentLevel ∈ [0.25, 0.26] leaves out 0.3" in note and "demonstration ended with" in note
    doc = read_goal(tmp_path / "g.ttl", knowledge)
    assert not check(read_environment(DEMOS / "pour" / "after.ttl", knowledge), doc, knowledge).satisfied


def test_unwritable_output(tmp_path):
    code, _, err = run_cli("learn", DEMOS / "pour" / "before.ttl", DEMOS / "pour" / "after.ttl",
                           "--answers", DEMOS / "pour" / "answers.yaml",
                           "-o", tmp_path / "no" / "such" / "g.ttl")
    assert code == 2 and "does not exist" in err


def test_states_that_share_no_entity(tmp_path):
    other = tmp_path / "other.ttl"
    other.write_text("@prefix kg: <https://w3id.org/kgoal#> .\n<urn:x:E> a kg:Environment ; "
                     "kg:hasEntity <urn:x:T> .\n<urn:x:T> a kg:Table .\n")
    code, _, err = run_cli("learn", DEMOS / "pour" / "before.ttl", other,
                           "--answers", DEMOS / "pour" / "answers.yaml", "-o", tmp_path / "g.ttl")
    assert code == 2 and "share no entity" in err


def test_difference_names_the_sub_data(knowledge):
    before = read_environment(DEMOS / "move" / "before.ttl", knowledge)
    after = read_environment(DEMOS / "move" / "after.ttl", knowledge)
    (change,) = difference(before, after, knowledge).entities
    (moved,) = change.changes
    assert moved.prop == KG.location and moved.reference_changed
    assert moved.describe() == "moved from BackTable to FrontTable"


def test_an_unchanged_entity_can_be_added(tmp_path, knowledge):
    answers = tmp_path / "a.yaml"
    answers.write_text((DEMOS / "pour" / "answers.yaml").read_text()
                       + "entities: [B, C1]\nproperties.C1: [isOpen]\nconcept.C1: Cup\n")
    code, out, err = run_cli("learn", DEMOS / "pour" / "before.ttl", DEMOS / "pour" / "after.ttl",
                             "--answers", answers, "-o", tmp_path / "g.ttl")
    assert code == 0, err
    cup = next(v for v in read_goal(tmp_path / "g.ttl", knowledge).goal.instance_variations
               if str(v.iri).endswith("C1"))
    assert cup.concept == ConceptVariation(KG.Cup)
    assert [(p.path, p.variation) for p in cup.properties] == [((KG.isOpen,), Fixed(True))]


def test_kinds_come_from_the_value_domain(knowledge):
    from kgoal.learning.learner import Learner

    learner = Learner(None, knowledge, None)
    assert [k for k, _ in learner._number_kinds(KG.contentLevel)] == [
        "closed", "fixed", "open", "left-open", "right-open", "at-least", "at-most", "outside", "any"]
    assert [k for k, _ in learner._number_kinds(KG.isOpen)] == ["fixed", "any"]


def demonstration(tmp_path, name: str, base: str, edits: list[tuple[str, str]]) -> tuple:
    """A demonstration made from a bundled state: `edits` turn its text into the state after."""
    before = (DEMOS / base / "before.ttl").read_text()
    after = before
    for old, new in edits:
        assert old in after, old
        after = after.replace(old, new, 1)
    paths = tmp_path / f"{name}_before.ttl", tmp_path / f"{name}_after.ttl"
    paths[0].write_text(before)
    paths[1].write_text(after)
    return paths


CUPS_FILLED = [  # both cups get 0.25 L from the carton
    ("kg:contentVolume 1.0 ; kg:contentLevel 0.60", "kg:contentVolume 1.0 ; kg:contentLevel 0.25"),
    ("kg:isOpen false", "kg:isOpen true"),
    ("kg:contentVolume 0.3 ; kg:contentLevel 0.10", "kg:contentVolume 0.3 ; kg:contentLevel 0.25"),
    ("kg:contentVolume 0.3 ; kg:contentLevel 0.0", "kg:contentVolume 0.3 ; kg:contentLevel 0.25"),
]


@pytest.mark.parametrize("answer, every", [(None, True), ("at-least", False)],
                         ids=["every by default", "at least"])
def test_entities_that_changed_alike_become_one_quantified_part(tmp_path, knowledge, answer, every):
    from kgoal.variations.quantifiers import CountedPart, Universal

    before, after = demonstration(tmp_path, "cups", "pour", CUPS_FILLED)
    answers = tmp_path / "a.yaml"
    answers.write_text(f"quantifier.C1+C2: {answer}\n" if answer else "{}\n")
    code, out, err = run_cli("learn", before, after, "--answers", answers, "--defaults",
                             "-o", tmp_path / "g.ttl")
    assert code == 0, err
    assert "quantifier.C1+C2" in out.splitlines()[0]
    doc = read_goal(tmp_path / "g.ttl", knowledge)
    assert doc.goal.instance_variations == ()
    (part,) = doc.goal.parts
    assert isinstance(part, Universal if every else CountedPart)
    concept = part.scope.concept if every else part.variation.concept
    assert concept == ConceptVariation(KG.Cup)
    requirement = part.requirement if every else part.variation
    assert [(p.path, p.variation) for p in requirement.properties] == [
        ((KG.contentLevel,), closed("0.23", "0.27"))]
    assert check(read_environment(after, knowledge), doc, knowledge).satisfied
    assert not check(read_environment(before, knowledge), doc, knowledge).satisfied
    # a third cup left empty: "every cup" no longer holds, "at least 2" still does
    third = after.read_text() + ('\nenv:C3 a kg:Cup ; kg:contentVolume 0.3 ; kg:contentLevel 0.0 .\n'
                                 'env:Kitchen kg:hasEntity env:C3 .\n')
    (tmp_path / "third.ttl").write_text(third)
    assert check(read_environment(tmp_path / "third.ttl", knowledge), doc, knowledge).satisfied \
        is not every


def test_each_keeps_a_part_per_entity(tmp_path, knowledge):
    before, after = demonstration(tmp_path, "cups", "pour", CUPS_FILLED)
    answers = tmp_path / "a.yaml"
    answers.write_text("quantifier.C1+C2: each\n")
    code, _, err = run_cli("learn", before, after, "--answers", answers, "--defaults",
                           "-o", tmp_path / "g.ttl")
    assert code == 0, err
    doc = read_goal(tmp_path / "g.ttl", knowledge)
    assert len(doc.goal.instance_variations) == 2 and doc.goal.parts == ()


def test_a_cup_set_on_another_object_is_on_the_entity_matched_to_its_part(tmp_path, knowledge):
    from kgoal.variations.relations import MatchedReference

    before, after = demonstration(tmp_path, "saucer", "move", [(
        "kg:location [ a kg:Location ; kg:reference env:FrontTable ;\n"
        "                  kg:pose [ a kg:Pose ; kg:x 0.30 ; kg:y -0.20",
        "kg:location [ a kg:Location ; kg:reference env:B ; kg:relation kg:OnTop ;\n"
        "                  kg:pose [ a kg:Pose ; kg:x 0.0 ; kg:y 0.0")])
    answers = tmp_path / "a.yaml"
    answers.write_text("{}\n")  # every default: on whichever entity plays B's part, B a bowl
    code, out, err = run_cli("learn", before, after, "--answers", answers, "--defaults",
                             "-o", tmp_path / "g.ttl")
    assert code == 0, err
    assert "kind.C1.location" in out and "concept.B" in out
    doc = read_goal(tmp_path / "g.ttl", knowledge)
    parts = {str(v.iri).rsplit("#", 1)[1]: v for v in doc.goal.instance_variations}
    cup, bowl = parts["C1"], parts["B"]
    (on,) = [p for p in cup.properties if isinstance(p.variation, MatchedReference)]
    assert on.path == (KG.location, KG.reference) and on.variation.part == bowl.iri
    (relation,) = [p for p in cup.properties if p.path == (KG.location, KG.relation)]
    assert relation.variation == Fixed(KG.OnTop)  # the relation shown, not any relation to B
    assert bowl.concept == ConceptVariation(KG.Bowl)
    assert check(read_environment(after, knowledge), doc, knowledge).satisfied
    assert not check(read_environment(before, knowledge), doc, knowledge).satisfied
    inside = tmp_path / "inside.ttl"
    inside.write_text(after.read_text().replace("kg:relation kg:OnTop", "kg:relation kg:Inside"))
    assert not check(read_environment(inside, knowledge), doc, knowledge).satisfied
