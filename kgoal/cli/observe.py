"""`kgoal observe RECORDING`: the states before and after a recorded demonstration, and its skills."""

from __future__ import annotations

import json
from pathlib import Path

from kgoal.cli import options
from kgoal.cli.options import EXIT_YES

NAME = "observe"
HELP = "observe a recorded demonstration: the states before and after, and the skills seen"
DESCRIPTION = ("Detect AprilTags in a recording, track the tagged entities, recognise skills and "
               "write the states.")


def add_arguments(parser) -> None:
    parser.add_argument("recording", metavar="RECORDING",
                        help="a folder of frames (frames.csv with times, optional depth), a video, or a "
                             "ROS 2 bag (MCAP or sqlite3: its folder or storage file)")
    parser.add_argument("--camera", metavar="CAM",
                        help="camera file (YAML or JSON); for a bag optional, its pose used instead of "
                             "/tf_static (the intrinsics come from camera_info)")
    parser.add_argument("--topics", metavar="TOPIC", nargs="+",
                        help="a bag's colour image topic (and its aligned depth and camera_info topics) "
                             "when it holds several cameras")
    parser.add_argument("--markers", metavar="MAP", required=True,
                        help="marker map: the environment before, its entities' tags (Turtle)")
    parser.add_argument("-o", "--output", metavar=("BEFORE", "AFTER"), nargs=2, required=True,
                        help="environment files to write")
    parser.add_argument("--skills", metavar="FILE", help="write the recognised skills as JSON")
    parser.add_argument("--fps", type=float, default=10.0,
                        help="frame rate of a folder without frames.csv (default 10)")
    parser.add_argument("--no-person", action="store_true",
                        help="do not track the demonstrator even when kgoal[person] is installed")
    parser.add_argument("--no-hands", action="store_true",
                        help="track the demonstrator's skeleton but not the hands (faster; no grasps)")
    options.add_ontology_option(parser, "concepts")


def run(args) -> int:
    from kgoal.cli.recording_inputs import camera_file, check_recording
    from kgoal.model.errors import InputFileError
    from kgoal.model.files import write_together
    from kgoal.perception.bags import is_bag
    from kgoal.perception.observe import observe
    from kgoal.rdf.environment_file import read_environment
    from kgoal.rdf.ontology import load_knowledge

    outputs = [Path(p) for p in (*args.output, *([args.skills] if args.skills else []))]
    options.check_outputs(outputs, args.recording, args.camera, args.markers, args.ontology)
    if not 0 < args.fps < float("inf"):  # also NaN
        raise InputFileError(f"--fps must be a positive number, not {args.fps}", file=args.recording)
    knowledge = load_knowledge(args.ontology)
    camera = camera_file(args.camera) if args.camera else None
    # a bag's frames are checked as they are read; --topics on a folder is refused by observe
    if camera is not None and not is_bag(Path(args.recording)) and not args.topics:
        check_recording(args.recording, camera)
    env = read_environment(args.markers, knowledge)
    result = observe(args.recording, camera, env, knowledge, args.markers, fps=args.fps, topics=args.topics,
                     person=not args.no_person, hands=not args.no_hands)
    texts = [result.before.turtle(knowledge), result.after.turtle(knowledge)]
    if args.skills:
        texts.append(json.dumps(result.to_json(), indent=2))
    write_together(dict(zip(outputs, texts, strict=True)))
    _say(result)
    print("wrote " + ", ".join(str(p) for p in outputs))
    return EXIT_YES


def _say(result) -> None:
    """How often each tag was seen, the skills recognised and the entities never seen."""
    from kgoal.model.knowledge import short

    print(f"observed {result.frames} frames; tags seen in "
          + ", ".join(f"{rate:.0%} (id {i})" for i, rate in
                      ((i, n / result.frames) for i, n in sorted(result.seen.items()))))
    print(result.person.note)
    for skill in result.skills:
        by = f"  by the {skill.hand.value} hand of {short(skill.agent)}" if skill.hand else ""
        print(f"  {skill.start:5.1f}-{skill.end:5.1f} s  {skill.call()}{by}"
              + ("  [inferred]" if skill.inferred else "") + f"\n      {skill.evidence}")
    for entity in result.unseen:
        print(f"  never seen: {short(entity)} (kept where the marker map puts it)")
