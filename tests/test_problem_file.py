"""Faults of a problem file itself are one line for every kind of file (te/le section, ``[[surface]]`` section,
wing): the three loaders share :func:`gearing_opt.files.reader.read_problem_file` (issue 14 items 1 and 13 were
first fixed for the te/le loader only; the wing and ``[[surface]]`` loaders raised RecursionError on a deeply
nested file and ValueError on a NUL byte in the path)."""

from __future__ import annotations

from pathlib import Path

import pytest

from gearing_opt.files.section import load_problem
from gearing_opt.files.schema import ProblemError
from gearing_opt.files.surfaces import load_surfaces_problem
from gearing_opt.files.wing import load_wing_problem

LOADERS = [load_problem, load_surfaces_problem, load_wing_problem]


@pytest.mark.parametrize("load", LOADERS, ids=lambda f: f.__name__)
@pytest.mark.parametrize("text, expected", [
    ("x = " + "[" * 600 + "]" * 600 + "\n", "nested too deeply"),
    ("x = 1" + "0" * 5000 + "\n", "more than 4300 digits"),
    ("", "the file is empty"),
    ("[wing\n", "not valid TOML"),
])
def test_a_bad_file_is_one_line(tmp_path: Path, load, text: str, expected: str) -> None:
    f = tmp_path / "p.toml"
    f.write_text(text)
    with pytest.raises(ProblemError) as err:
        load(f)
    msg = str(err.value)
    assert expected in msg and msg.startswith(str(f)) and "\n" not in msg


@pytest.mark.parametrize("load", LOADERS, ids=lambda f: f.__name__)
def test_a_bad_path_is_one_line(tmp_path: Path, load) -> None:
    with pytest.raises(ProblemError, match="NUL byte"):
        load(str(tmp_path / "a\0b.toml"))
    loop = tmp_path / "loop.toml"
    loop.symlink_to(loop)
    with pytest.raises(ProblemError, match="symbolic link"):
        load(loop)
    with pytest.raises(ProblemError, match="no such file"):
        load(tmp_path / "missing.toml")
