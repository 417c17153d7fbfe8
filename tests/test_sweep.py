"""`kgoal sweep`: variants drawn as specified, the same results serially and on Dask clusters
(local, and a scheduler with workers started here), a killed worker losing nothing, resumed
sweeps, recorded states, bad specs, and a report that a browser draws."""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from decimal import Decimal
from pathlib import Path

import numpy as np
import pytest
from helpers import ENV_NS, free_port, run_cli

from kgoal.model.environment import validate_environment
from kgoal.model.terms import KG
from kgoal.rdf.environment_file import read_environment
from kgoal.rdf.ontology import load_knowledge
from kgoal.sweep.episode import Mode
from kgoal.sweep.fanout import Workers
from kgoal.sweep.job import variant_job
from kgoal.sweep.results import comparable, wilson_interval
from kgoal.sweep.spec import read_spec
from kgoal.sweep.variants import draw_variant, movable_entities
from kgoal.world.layout import footprint_radius, layout

ROOT = Path(__file__).resolve().parents[1]
KITCHEN = ROOT / "examples" / "kitchen" / "kitchen.ttl"
INTERVAL = ROOT / "examples" / "kitchen" / "goals" / "interval.ttl"


@pytest.fixture(scope="module")
def kitchen():
    knowledge = load_knowledge()
    env = read_environment(KITCHEN, knowledge)
    return knowledge, env, read_spec(None, env, knowledge)


def test_variants_depend_on_seed_and_index_alone(kitchen):
    knowledge, env, spec = kitchen
    first = draw_variant(env, knowledge, spec, 5, 3)
    assert draw_variant(env, knowledge, spec, 5, 3).environment == first.environment
    assert draw_variant(env, knowledge, spec, 5, 4).environment != first.environment
    assert draw_variant(env, knowledge, spec, 6, 3).environment != first.environment


def test_variants_stand_inside_their_tops_apart_and_within_reach(kitchen):
    knowledge, env, spec = kitchen
    placement = spec.placement
    for index in range(60):
        variant = draw_variant(env, knowledge, spec, 11, index)
        validate_environment(variant.environment, knowledge)  # levels within volumes, unit quaternions
        world = layout(variant.environment, knowledge)
        frames = {iri: np.array(pose[0]) for iri, pose in world.frames.items()}
        base = frames[world.robots[0]]
        for spot in variant.placed:
            top = variant.environment.entities[spot.support]
            assert abs(spot.x) + spot.radius <= float(top.value(KG.width)) / 2 - placement.margin + 1e-9
            assert abs(spot.y) + spot.radius <= float(top.value(KG.depth)) / 2 - placement.margin + 1e-9
            where = frames[spot.entity]
            assert math.hypot(*(where - base)[:2]) >= placement.base_clearance + spot.radius - 1e-3
            if str(spot.support).endswith("FrontTable"):  # the back table is beyond reach anyway
                assert math.dist(where, base) <= placement.reach_share * 0.855 + 1e-3
        for a in variant.placed:
            for b in variant.placed:
                if a is not b and a.support == b.support:
                    assert math.hypot(a.x - b.x, a.y - b.y) >= a.radius + b.radius + placement.spacing - 1e-3
        for iri in movable_entities(env, knowledge):
            node = variant.environment.entities[iri]
            if node.value(KG.contentVolume) is not None:
                assert Decimal(0) <= node.value(KG.contentLevel) <= node.value(KG.contentVolume)
                assert footprint_radius(world.solids[iri].shape, world.solids[iri].size) > 0


def test_every_quantity_the_spec_names_varies(kitchen):
    knowledge, env, spec = kitchen
    drawn = [draw_variant(env, knowledge, spec, 2, i).quantities for i in range(40)]
    for name in ("B x", "B yaw", "M contentVolume", "C1 contentLevel", "M isOpen", "C2 friction", "B mass"):
        assert len({q[name] for q in drawn}) > 1, name


def test_wilson_interval_is_honest_at_the_ends():
    low, high = wilson_interval(0, 20)
    assert low == 0 and 0.1 < high < 0.2
    low, high = wilson_interval(20, 20)
    assert high == 1 and 0.8 < low < 0.9
    low, high = wilson_interval(6, 16)
    assert low < 6 / 16 < high


def _sweep(tmp_path, name, mode="plan", variants=12, workers=0, seed=4, **extra):
    job = variant_job(str(KITCHEN), str(INTERVAL), str(tmp_path / name), variants=variants, seed=seed,
                      mode=Mode(mode), workers=Workers(workers, extra.pop("scheduler", None)), **extra)
    results, summary, already = job.run()
    return results, summary, already


def test_serial_and_local_cluster_give_the_same_results(tmp_path):
    serial, summary, _ = _sweep(tmp_path, "serial", variants=16)
    cluster, _, _ = _sweep(tmp_path, "cluster", variants=16, workers=2, batch=3)
    assert [comparable(r) for r in serial] == [comparable(r) for r in cluster]
    assert summary.total == 16 and {r["status"] for r in serial} <= {"planned", "satisfied", "unreachable"}


def test_a_resumed_sweep_runs_only_what_is_missing(tmp_path):
    whole, _, _ = _sweep(tmp_path, "whole", variants=10)
    folder = tmp_path / "cut"
    _sweep(tmp_path, "cut", variants=10)
    lines = (folder / "results.jsonl").read_text().splitlines()
    (folder / "results.jsonl").write_text("\n".join(lines[:4]) + "\n" + lines[4][:25])  # torn last line
    resumed, _, already = _sweep(tmp_path, "cut", variants=10)
    assert already == 4
    assert [comparable(r) for r in resumed] == [comparable(r) for r in whole]
    assert len((folder / "results.jsonl").read_text().splitlines()) == 10


def test_a_folder_of_another_sweep_is_refused(tmp_path):
    _sweep(tmp_path, "one", variants=3)
    code, _, err = run_cli("sweep", str(KITCHEN), str(INTERVAL), "--variants", "3", "--seed", "99",
                           "--mode", "plan", "--workers", "0", "-o", str(tmp_path / "one"))
    assert code == 2 and "holds a sweep with other inputs" in err


def test_run_mode_reports_failures_and_liquid(tmp_path):
    results, summary, _ = _sweep(tmp_path, "run", mode="run", variants=3)
    assert summary.total == 3
    for result in results:
        assert result["status"] in {"satisfied", "reached", "not reached", "unreachable", "error"}
        assert Decimal(result["litres_lost"]) >= 0 and result["simulated_seconds"] >= 0
        assert Decimal(result["litres_unaccounted"]) == 0  # every litre lost is in the run's ledger
        if not result["success"]:
            assert result["reason"]


def test_the_command_writes_results_and_a_report(tmp_path):
    out = tmp_path / "cli"
    code, stdout, _ = run_cli("sweep", str(KITCHEN), str(INTERVAL), "--variants", "8", "--mode", "plan",
                              "--workers", "0", "-o", str(out))
    assert code in (0, 1)
    assert "of 8 succeeded" in stdout and "95 % interval" in stdout
    assert len((out / "results.jsonl").read_text().splitlines()) == 8
    assert (out / "report.html").read_text().count('<img class="plot"') >= 3


@pytest.mark.parametrize("spec, words", [
    ("placement: {entities: [Q]}", "'Q', which is no entity"),
    ("volumes: {kg:Cup: [0.3, 0.2]}", "is empty"),
    ("volumes: {kg:Cup: [-0.1, 0.2]}", "the ontology forbids for kg:contentVolume"),
    ("contents: {level_share: [0.5, 1.5]}", "above the container's contentVolume"),
    ("volumes: {kg:Spaceship: [0.1, 0.2]}", "not a concept of the ontology"),
    ("volumes: {kg:Table: [0.1, 0.2]}", "not a kg:Container"),
    ("physics: {friction: [0.5, .nan]}", "two finite numbers"),
    ("colours: {}", "unknown block 'colours'"),
    ("placement: [1, 2", "is not valid YAML"),
    ("placement: {margin: 0.7}", "too small for B"),
])
def test_bad_specs_are_refused_in_one_sentence(tmp_path, spec, words):
    path = tmp_path / "vary.yaml"
    path.write_text(spec)
    code, stdout, err = run_cli("sweep", str(KITCHEN), str(INTERVAL), "--vary", str(path), "--variants", "2",
                                "--mode", "check", "--workers", "0", "-o", str(tmp_path / "out"))
    assert code == 2 and stdout == ""
    assert words in err and str(path) in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out" / "results.jsonl").exists()


def test_a_block_set_to_null_varies_nothing_of_its_kind(tmp_path, kitchen):
    knowledge, env, _ = kitchen
    path = tmp_path / "still.yaml"
    path.write_text("placement: null\ncontents: null\nvolumes: null\nphysics: null\n")
    spec = read_spec(path, env, knowledge)
    assert draw_variant(env, knowledge, spec, 1, 1).environment == env
    results, _, _ = _sweep(tmp_path, "still", variants=2, spec_file=str(path))
    assert [r["status"] for r in results] == ["planned", "planned"]


def test_recorded_states_from_files_and_from_a_store(tmp_path):
    code, stdout, _ = run_cli("sweep", str(INTERVAL), "--environments", str(ROOT / "examples/kitchen/*.ttl"),
                              "--mode", "check", "--workers", "0", "-o", str(tmp_path / "files"))
    assert code == 1 and "0 of 2 succeeded" in stdout
    store = tmp_path / "store"
    for name in ("urn:home:1", "urn:home:2", "urn:other:1"):
        code, _, _ = run_cli("store", "put", str(store), name, str(KITCHEN))
        assert code == 0
    code, stdout, _ = run_cli("sweep", str(INTERVAL), "--store", str(store), "--prefix", "urn:home:",
                              "--mode", "plan", "--workers", "0", "-o", str(tmp_path / "fleet"))
    assert code == 0 and "2 of 2 succeeded" in stdout
    lines = (tmp_path / "fleet" / "results.jsonl").read_text().splitlines()
    assert sorted(json.loads(line)["variant"] for line in lines) == ["urn:home:1", "urn:home:2"]


@pytest.fixture
def dask_cluster():
    """A `dask scheduler` and two `dask worker` processes on loopback, as on real machines."""
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = [str(Path(sys.executable).with_name("dask"))]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "env": env}
    scheduler = subprocess.Popen([*dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                                  "--no-dashboard"], **quiet)
    workers = [subprocess.Popen([*dask, "worker", address, "--nthreads", "1", "--nworkers", "1",
                                 "--no-dashboard", "--no-nanny"], **quiet) for _ in range(2)]
    _wait_for_workers(address, 2)
    yield address, workers
    for process in [*workers, scheduler]:
        process.kill()
        process.wait(timeout=30)


def _wait_for_workers(address: str, count: int) -> None:
    from distributed import Client

    with Client(address, timeout="30s") as client:
        client.wait_for_workers(count, timeout=60)


def test_a_remote_scheduler_gives_the_serial_results(tmp_path, dask_cluster):
    address, _ = dask_cluster
    serial, _, _ = _sweep(tmp_path, "serial", variants=10)
    remote, _, _ = _sweep(tmp_path, "remote", variants=10, scheduler=address, batch=2)
    assert [comparable(r) for r in serial] == [comparable(r) for r in remote]


def test_a_worker_killed_mid_sweep_loses_nothing(tmp_path, dask_cluster):
    address, workers = dask_cluster
    folder = tmp_path / "killed"
    command = [str(Path(sys.executable).with_name("kgoal")), "sweep", str(KITCHEN), str(INTERVAL),
               "--variants", "6", "--mode", "run", "--batch", "1", "--scheduler", address, "-o", str(folder)]
    sweep = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                             env={**os.environ, "PYTHONPATH": str(ROOT)})
    results = folder / "results.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (results.exists() and results.read_text().strip()):
        time.sleep(0.2)
    workers[0].send_signal(signal.SIGKILL)
    out, _ = sweep.communicate(timeout=300)
    keys = [json.loads(line)["variant"] for line in results.read_text().splitlines()]
    assert sorted(keys) == list(range(6)), out
    statuses = {json.loads(line)["status"] for line in results.read_text().splitlines()}
    assert "error" not in statuses, out  # the killed worker's task ran again on the other worker


def test_the_report_draws_its_plots_in_a_browser(tmp_path):
    browser = shutil.which("chromium")
    if browser is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is not installed: .ci/run installs Debian's chromium package")
        pytest.skip("chromium is not installed (CI installs it)")
    out = tmp_path / "report"
    run_cli("sweep", str(KITCHEN), str(INTERVAL), "--variants", "3", "--mode", "run", "--workers", "0",
            "-o", str(out))
    dom = subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                          "--disable-background-networking", "--disable-component-update", "--disable-sync",
                          f"--user-data-dir={tmp_path / 'profile'}", "--dump-dom",
                          (out / "report.html").as_uri()], capture_output=True, text=True, timeout=120).stdout
    drawn = int(dom.split('data-plots-drawn="', 1)[1].split('"', 1)[0])
    assert drawn == dom.count('<img class="plot"') >= 4


def test_keep_goal_reachable_redraws_only_the_unreachable_variants(tmp_path):
    spec = tmp_path / "reachable.yaml"
    spec.write_text("contents:\n  level_share: [0.0, 0.9]\n  open_probability: {kg:Carton: 0.5}\n"
                    "  keep_goal_reachable: true\n")
    plain, _, _ = _sweep(tmp_path, "plain", variants=60, seed=3)
    kept, _, _ = _sweep(tmp_path, "kept", variants=60, seed=3, spec_file=str(spec))
    unreachable = {r["variant"] for r in plain if r["status"] == "unreachable"}
    assert unreachable, "seed 3 draws some variants the planner cannot reach"
    assert not any(r["status"] == "unreachable" for r in kept)
    for before, after in zip(plain, kept, strict=True):
        if before["variant"] not in unreachable:
            assert comparable(before) == comparable(after)  # a reachable draw is kept as it was


def test_a_failing_variant_is_written_as_it_was_run_even_when_redrawn(tmp_path, knowledge):
    """With keep_goal_reachable a variant may be a later draw; the report's Turtle file of it
    must be that draw, not the first one (which the planner proved unreachable)."""
    from kgoal.sweep.episode import drawn_variant, load_context
    from kgoal.sweep.job import variant_job

    spec = tmp_path / "reachable.yaml"
    spec.write_text("contents:\n  level_share: [0.0, 0.9]\n  keep_goal_reachable: true\n")
    job = variant_job(str(KITCHEN), str(ROOT / "examples" / "kitchen" / "goals" / "bowl_from_cup.ttl"),
                      str(tmp_path / "out"),
                      variants=8, seed=0, mode=Mode.PLAN, spec_file=str(spec))
    loaded = load_context(job.context)
    redrawn = [i for i in range(8) if drawn_variant(job.context, loaded, i).attempt > 0]
    assert redrawn, "some of the first variants of seed 0 need a redraw for this test to mean anything"
    from types import SimpleNamespace

    from kgoal.rdf.environment_file import read_environment
    from kgoal.sweep.report import _variant_files

    folder = tmp_path / "report"
    folder.mkdir()
    links = _variant_files(folder, job.context, SimpleNamespace(causes=[("a cause", 1, redrawn[:1])]))
    written = read_environment(folder / links[redrawn[0]], knowledge)
    ran = drawn_variant(job.context, loaded, redrawn[0]).environment
    level = KG.contentLevel
    assert written.entity(ENV_NS + "B").value(level) == ran.entity(ENV_NS + "B").value(level)
