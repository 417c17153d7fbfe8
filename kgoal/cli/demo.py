"""`kgoal demo`: the whole loop, end to end, on the bundled demonstration kitchen.

1. render a demonstration in PyBullet: someone pours 0.20 L from the milk carton into the bowl,
   seen by a 640 x 480 RGB-D camera, every object wearing its AprilTag;
2. observe it: tags -> poses -> tracks -> recognised skills -> the states before and after;
3. learn a goal from them with scripted answers (a liquid container holding 0.28-0.32 L);
4. run that goal on a different kitchen with the Panda, reading back after every skill.
Each stage prints what it found; their files are moved into the output folder together at the end.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from kgoal.cli.options import EXIT_NO, EXIT_YES

if TYPE_CHECKING:
    from kgoal.model.knowledge import Knowledge
    from kgoal.perception.observe import Observation

NAME = "demo"
HELP = "the whole loop: render a demonstration, observe it, learn a goal, run it on another kitchen"
DESCRIPTION = ("Render a demonstration, observe it, learn a goal with scripted answers and execute it "
               "on a different kitchen.")
NS = "https://w3id.org/kgoal/examples/kitchen#"
FPS = 10


def add_arguments(parser) -> None:
    parser.add_argument("-o", "--output", metavar="DIR", default="kgoal-demo",
                        help="folder for every stage's files (default: kgoal-demo)")
    parser.add_argument("--no-video", action="store_true", help="do not record the run")


def run(args) -> int:
    from kgoal.cli.options import output_folder
    from kgoal.rdf.ontology import load_knowledge

    result = demo(output_folder(args.output), load_knowledge(), video=not args.no_video)
    print(("SATISFIED" if result.satisfied else "NOT SATISFIED") + f": the demonstrated goal, run on "
          f"another kitchen; everything is in {result.folder}")
    return EXIT_YES if result.satisfied else EXIT_NO


@dataclass(frozen=True)
class DemoResult:
    satisfied: bool
    folder: Path
    position_error_mm: float  # median, entity frames against the rendered truth
    recognised: tuple[str, ...]


@dataclass(frozen=True)
class _Setting:
    """What every stage needs: the knowledge, the output folder, the demonstration's files
    (marker map, camera, answers) and where to say what it found."""

    knowledge: Knowledge
    folder: Path
    files: Path
    say: Callable[[str], None]


def demo(folder: str | Path, knowledge: Knowledge, say: Callable[[str], None] = print,
         video: bool = True) -> DemoResult:
    import shutil
    import tempfile

    from kgoal.model.resources import data_dir

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    # every stage writes into a staging folder beside the output, moved into it only when the
    # whole loop has run: a demo that fails half-way leaves the folder as it was
    staging = Path(tempfile.mkdtemp(prefix=f".{folder.name}-", dir=folder.parent))
    try:
        setting = _Setting(knowledge, staging, data_dir("examples") / "demonstrations" / "camera", say)
        watched = _watch(setting)
        goal = _learn(setting, watched.observation.before, watched.observation.after)
        satisfied = _execute(setting, goal, video)
        for made in staging.iterdir():
            target = folder / made.name
            if target.is_dir() and not target.is_symlink():
                shutil.rmtree(target)
            os.replace(made, target)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return DemoResult(satisfied, folder, watched.position_error_mm, watched.recognised)


@dataclass(frozen=True)
class _Watched:
    observation: Observation
    position_error_mm: float
    recognised: tuple[str, ...]


def _watch(setting: _Setting) -> _Watched:
    """Stages 1 and 2: render the demonstration, then observe it as a recording."""
    import statistics

    from kgoal.model.files import write_text_atomically
    from kgoal.perception.observe import observe
    from kgoal.simulation.render import pose_errors, render_pour_demonstration

    knowledge, folder = setting.knowledge, setting.folder
    shown = render_pour_demonstration(knowledge, folder / "recording", fps=FPS)
    kitchen, camera, recording, map_file = shown.kitchen, shown.camera, shown.recording, shown.markers_file
    setting.say(f"1. rendered the demonstration: pour 0.20 L from M into B, {shown.script.duration:.1f} s at "
                f"{FPS} frames per second ({camera.width}x{camera.height}, RGB-D) in {recording}")

    observation = observe(recording, camera, kitchen, knowledge, map_file)
    observation.before.write(folder / "before.ttl", knowledge)
    observation.after.write(folder / "after.ttl", knowledge)
    write_text_atomically(folder / "skills.json", json.dumps(observation.to_json(), indent=2))
    positions, _ = pose_errors(observation.tracks, recording)
    error = statistics.median(positions)
    recognised = tuple(s.call() + (" inferred" if s.inferred else "") for s in observation.skills)
    setting.say(f"2. observed {observation.frames} frames; median position error {error:.1f} mm; "
                "recognised: " + "; ".join(recognised))
    return _Watched(observation, error, recognised)


def _learn(setting: _Setting, before, after):
    """Stage 3: the goal learnt with the scripted answers, read back from the file it went to."""
    from kgoal.check.comparison import describe
    from kgoal.check.difference import difference
    from kgoal.learning.learner import learn
    from kgoal.learning.questions import ScriptedAnswers
    from kgoal.model.files import write_text_atomically
    from kgoal.rdf.goals import goal_to_graph, read_goal

    knowledge, goal_file = setting.knowledge, setting.folder / "goal.ttl"
    answers = ScriptedAnswers.read(setting.files / "answers.yaml")
    learned = learn(difference(before, after, knowledge), knowledge, answers)
    write_text_atomically(goal_file, goal_to_graph(learned.goal).serialize(format="turtle"))
    goal = read_goal(goal_file, knowledge)  # the file a user would take away
    setting.say(f"3. learned a goal from {len(learned.asked)} answered questions: "
                + "; ".join(describe(v) for v in goal.goal.instance_variations) + f" -> {goal_file}")
    return goal


def _execute(setting: _Setting, goal, video: bool) -> bool:
    """Stage 4: the learnt goal run by the Panda on the robot kitchen."""
    from kgoal.cli.report import run_text
    from kgoal.model.files import write_text_atomically
    from kgoal.model.resources import data_dir
    from kgoal.rdf.environment_file import read_environment
    from kgoal.simulation.recording import Recorder
    from kgoal.simulation.run import run as execute

    knowledge, folder = setting.knowledge, setting.folder
    target = read_environment(data_dir("examples") / "kitchen" / "kitchen.ttl", knowledge)
    recorder = Recorder(folder / "run.mp4") if video else None
    result = execute(target, goal, knowledge, observers=(recorder,) if recorder else ())
    result.final.write(folder / "final.ttl", knowledge)
    write_text_atomically(folder / "trace.json", json.dumps(result.to_json(), indent=2, ensure_ascii=False))
    if recorder is not None:
        recorder.write()
    setting.say("4. ran the learned goal on the robot kitchen (examples/kitchen/kitchen.ttl):\n   "
                + run_text(result).replace("\n", "\n   "))
    return result.satisfied
