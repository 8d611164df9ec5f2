"""The studies shipped inside the package (``wheeliekit/studies/*.toml``), found through the package
itself, never through the source tree: ``wheeliekit studies`` lists them and ``sweep run NAME``
runs one by name."""

from __future__ import annotations

from contextlib import contextmanager
from importlib import resources
from pathlib import Path
from typing import Iterator

from wheeliekit.errors import UnknownNameError
from wheeliekit.sweeps.load import load_spec
from wheeliekit.sweeps.points import count_points
from wheeliekit.sweeps.registry import controller_meanings
from wheeliekit.sweeps.spec import StudySpec

STUDY_COLUMNS = {"name": ("-", "what `sweep run NAME` accepts"),
                 "study": ("-", "the study's own name (its [study] name)"),
                 "plant": ("-", "wheelie (seed 000) or balance (seed 001)"),
                 "task": ("-", "what each point computes"),
                 "points": ("-", "number of points the study expands to"),
                 "description": ("-", "what it is for")}


def _folder():
    return resources.files("wheeliekit").joinpath("studies")


def shipped_names() -> list[str]:
    """Names of the shipped studies (file stems), sorted."""
    return sorted(f.name[:-5] for f in _folder().iterdir() if f.name.endswith(".toml"))


def shipped_text(name: str) -> str:
    """The TOML text of the shipped study ``name``: a template for a study of your own;
    UnknownNameError if there is none."""
    if name not in shipped_names():
        raise UnknownNameError("study", name, shipped_names())
    return _folder().joinpath(f"{name}.toml").read_text(encoding="utf-8")


def controller_notes(spec: StudySpec) -> str:
    """Every controller name ``spec``'s task accepts, each with what it is, as TOML comment lines
    (`wheeliekit studies --show` prints them after the study, which stays a valid template)."""
    meanings = controller_meanings(spec)
    width = max(len(name) for name in meanings)
    lines = [f"# Controllers a {spec.plant}/{spec.task} study may list in controllers = [...]:"]
    lines += [f"#   {name:<{width}}  {meaning}" for name, meaning in meanings.items()]
    return "\n".join(lines) + "\n"


@contextmanager
def _as_file(name: str) -> Iterator[Path]:
    """A real file path for a shipped study (zip-safe: copied out if the package is zipped)."""
    with resources.as_file(_folder().joinpath(f"{name}.toml")) as path:
        yield path


def load_shipped(name: str) -> StudySpec:
    """The shipped study ``name`` as a StudySpec, validated like any other; UnknownNameError if
    there is none."""
    if name not in shipped_names():
        raise UnknownNameError("study", name, shipped_names())
    with _as_file(name) as path:
        return load_spec(path)


def resolve_spec(name_or_path: str | Path) -> StudySpec:
    """The StudySpec of ``name_or_path``: a TOML file or a shipped study's name, as ``sweep run``
    accepts; a path wins when both exist (a name ending in .toml, an existing path or one with a
    folder is read as a file)."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists() or path.parent != Path("."):
        return load_spec(path)
    return load_shipped(str(name_or_path))


def describe_shipped() -> list[dict]:
    """One row per shipped study: name, study, plant, task, points, description."""
    rows = []
    for name in shipped_names():
        spec = load_shipped(name)
        rows.append({"name": name, "study": spec.name, "plant": spec.plant, "task": spec.task,
                     "points": count_points(spec), "description": spec.description})
    return rows

