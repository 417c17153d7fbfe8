"""Real SPARQL stores on loopback for the store tests, each started by a fixture and stopped
after its module."""

from __future__ import annotations

import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers import free_port

from kgoal.rdf.store import RemoteStore, StoreError


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """`oxigraph serve` on a free loopback port, with its data in a temporary folder."""
    binary = shutil.which("oxigraph") or str(Path(sys.executable).parent / "oxigraph")
    if not Path(binary).exists():
        pytest.fail("the oxigraph server is not installed (pip install oxigraph)")
    port = free_port()
    process = subprocess.Popen([binary, "serve", "--location", str(tmp_path_factory.mktemp("oxigraph")),
                                "--bind", f"127.0.0.1:{port}"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:
        try:
            RemoteStore(url, timeout=1).graphs()
            break
        except StoreError:
            time.sleep(0.1)
    else:
        process.kill()
        pytest.fail("the oxigraph server did not start")
    yield url
    process.terminate()
    process.wait(timeout=10)
