"""`kgoal demo`: the whole loop, end to end, on the bundled demonstration kitchen.

1. render a demonstration in PyBullet: someone pours 0.20 L from the milk carton into the bowl,
   seen by a 640 x 480 RGB-D camera, every object wearing its AprilTag;
2. observe it: tags -> poses -> tracks -> recognised skills -> the states before and after;
3. learn a goal from them with scripted answers (a liquid container holding 0.28-0.32 L);
4. run that goal on a different kitchen with the Panda, reading back after every skill.
Each stage prints what it found and writes its files into the output folder.
"""

from __future__ import annotations

import json
import statistics
from collections.abc import Callable
from dataclasses import dataclass
from decimal import Decimal
from pathlib import Path

from rdflib import URIRef

from kgoal.check.comparison import describe
from kgoal.model.files import write_text_atomically
from kgoal.model.knowledge import Knowledge
from kgoal.model.resources import data_dir
from kgoal.rdf.environment_file import read_environment
from kgoal.rdf.goals import goal_to_graph, read_goal

NS = "https://w3id.org/kgoal/examples/kitchen#"
FPS = 10


@dataclass(frozen=True)
class DemoResult:
    satisfied: bool
    folder: Path
    position_error_mm: float  # median, entity frames against the rendered truth
    recognised: tuple[str, ...]


def demo(folder: str | Path, knowledge: Knowledge, say: Callable[[str], None] = print,
         video: bool = True) -> DemoResult:
    from kgoal.check.difference import difference
    from kgoal.cli.report import run_text
    from kgoal.learning.learner import learn
    from kgoal.learning.questions import ScriptedAnswers
    from kgoal.perception.camera import read_camera
    from kgoal.perception.markers import marker_map
    from kgoal.perception.observe import observe
    from kgoal.simulation.recording import Recorder
    from kgoal.simulation.render import pose_errors, pour_script, render
    from kgoal.simulation.run import run
    from kgoal.simulation.scene import build_scene

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    examples = data_dir("examples")
    demo_files = examples / "demonstrations" / "camera"
    map_file, camera_file = demo_files / "markers.ttl", demo_files / "camera.yaml"
    kitchen = read_environment(map_file, knowledge)
    camera = read_camera(camera_file)
    markers = marker_map(kitchen, map_file)

    with build_scene(kitchen, knowledge, robots=False) as scene:
        script = pour_script(scene, URIRef(NS + "M"), URIRef(NS + "B"), Decimal("0.20"))
    recording = render(kitchen, knowledge, markers, script, camera, folder / "recording", fps=FPS)
    say(f"1. rendered the demonstration: pour 0.20 L from M into B, {script.duration:.1f} s at {FPS} "
        f"frames per second ({camera.width}x{camera.height}, RGB-D) in {recording}")

    observation = observe(recording, camera, kitchen, knowledge, map_file)
    observation.before.write(folder / "before.ttl", knowledge)
    observation.after.write(folder / "after.ttl", knowledge)
    write_text_atomically(folder / "skills.json", json.dumps(observation.to_json(), indent=2))
    positions, _ = pose_errors(observation.tracks, recording)
    error = statistics.median(positions)
    recognised = tuple(s.call() + (" inferred" if s.inferred else "") for s in observation.skills)
    say(f"2. observed {observation.frames} frames; median position error {error:.1f} mm; recognised: "
        + "; ".join(recognised))

    answers = ScriptedAnswers.read(demo_files / "answers.yaml")
    learned = learn(difference(observation.before, observation.after, knowledge), knowledge, answers)
    write_text_atomically(folder / "goal.ttl", goal_to_graph(learned.goal).serialize(format="turtle"))
    goal = read_goal(folder / "goal.ttl", knowledge)  # the file a user would take away
    say(f"3. learned a goal from {len(learned.asked)} answered questions: "
        + "; ".join(describe(v) for v in goal.goal.instance_variations) + f" -> {folder / 'goal.ttl'}")

    target = read_environment(examples / "kitchen" / "kitchen.ttl", knowledge)
    recorder = Recorder(folder / "run.mp4") if video else None
    result = run(target, goal, knowledge, observers=(recorder,) if recorder else ())
    result.final.write(folder / "final.ttl", knowledge)
    write_text_atomically(folder / "trace.json", json.dumps(result.to_json(), indent=2, ensure_ascii=False))
    if recorder is not None:
        recorder.write()
    say("4. ran the learned goal on the robot kitchen (examples/kitchen/kitchen.ttl):\n   "
        + run_text(result).replace("\n", "\n   "))
    return DemoResult(result.satisfied, folder, error, recognised)
