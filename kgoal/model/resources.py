"""Where the ontology and the shapes live, installed or in a source checkout.

The wheel carries `ontology/` and `shapes/` inside the package (force-included); an editable
install or a plain checkout finds them at the top of the repository instead.
"""

from __future__ import annotations

from pathlib import Path

_PACKAGE_DIR = Path(__file__).resolve().parents[1]


def data_dir(name: str) -> Path:
    """The folder `ontology` or `shapes`, preferring the copy inside the installed package."""
    for candidate in (_PACKAGE_DIR / name, _PACKAGE_DIR.parent / name):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"kgoal's {name}/ folder is neither in {_PACKAGE_DIR} nor beside it")


def ontology_path() -> Path:
    """The main ontology file, `kgoal.ttl`."""
    return data_dir("ontology") / "kgoal.ttl"


def ontology_files() -> list[Path]:
    """Every Turtle module of the ontology, the main file first."""
    main = ontology_path()
    return [main, *sorted(p for p in main.parent.glob("*.ttl") if p != main)]
