"""The installed wheel carries the ontology and the shapes, and kgoal finds them there."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile

import pytest
from helpers import ROOT


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                    "--quiet", "-w", str(out), str(ROOT)], check=True, capture_output=True)
    (path,) = out.glob("kgoal-*.whl")
    return path


def test_wheel_contains_ontology_and_shapes(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    assert "kgoal/ontology/kgoal.ttl" in names
    assert "kgoal/shapes/value_domains.ttl" in names
    assert any(n.endswith("entry_points.txt") for n in names)


def test_installed_copy_is_used(wheel, tmp_path):
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    script = (
        "import kgoal, kgoal.model.resources as r, kgoal.rdf.ontology as k\n"
        "print(kgoal.__file__)\nprint(r.ontology_path())\nprint(r.data_dir('shapes'))\n"
        "print(len(k.load_knowledge().classes))\n"
    )
    env = {**os.environ, "PYTHONPATH": str(site)}
    done = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, env=env, check=True,
                          capture_output=True, text=True)
    package, ontology, shapes, classes = done.stdout.split("\n")[:4]
    assert package.startswith(str(site))
    assert ontology.startswith(str(site)) and shapes.startswith(str(site))
    assert int(classes) > 50


def test_wheel_ships_the_user_queries_apart_from_the_internal_ones(wheel, tmp_path):
    names = zipfile.ZipFile(wheel).namelist()
    assert "kgoal/queries/skills_changing.rq" in names  # shown by `kgoal query --list`
    assert "kgoal/rdf/queries/skill_parameters.rq" in names  # run by the planner
    assert "kgoal/rdf/queries/skills_changing.rq" not in names
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    script = "import kgoal.rdf.sparql as s\nprint(s.shipped_folder())\nprint(sorted(s.shipped()))\n"
    env = {**os.environ, "PYTHONPATH": str(site)}
    done = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, env=env, check=True,
                          capture_output=True, text=True)
    folder, shipped = done.stdout.split("\n")[:2]
    assert folder == str(site / "kgoal" / "queries")
    assert "trace_distance" in shipped and "skill_parameters" not in shipped
