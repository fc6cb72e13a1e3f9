"""The complete example files of docs/contract.md ("Examples: one complete file of each kind") are real files.

Each ```toml block under that heading is written out and loaded with ``go.load``: it must load, be of the kind
its place names (te/le section, ``[[surface]]`` section, wing, in that order), and pass ``gearing-opt check``
with exit status 0 and no error line. Guards against: a documented example that no longer loads (a renamed or
removed key, a changed range), an example of the wrong kind, a kind without an example, and a key in an example
without its comment. The examples are not solved (``check`` only), so the test is fast.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import gearing_opt as go
from tests._cli_helpers import ROOT, run_cli

HEADING = "### Examples: one complete file of each kind"
#: the kinds, in the order the examples appear, and the class ``go.load`` returns for each
KINDS = (("section", go.Problem), ("surfaces", go.SurfacesProblem), ("wing", go.WingProblem))


def _examples() -> list[str]:
    text = (ROOT / "docs" / "contract.md").read_text()
    assert HEADING in text, "docs/contract.md has no examples heading"
    body = text.split(HEADING, 1)[1]
    body = re.split(r"\n#{1,3} ", body, maxsplit=1)[0]  # up to the next heading of the same or a higher level
    return re.findall(r"```toml\n(.*?)```", body, flags=re.S)


EXAMPLES = _examples()


def test_one_example_per_kind() -> None:
    assert len(EXAMPLES) == len(KINDS), f"{len(EXAMPLES)} toml blocks under the examples heading"


@pytest.mark.parametrize("index,kind,cls", [(i, k, c) for i, (k, c) in enumerate(KINDS)],
                         ids=[k for k, _ in KINDS])
def test_example_loads_as_its_kind_and_checks(tmp_path: Path, index: int, kind: str, cls: type) -> None:
    path = tmp_path / f"example-{kind}.toml"
    path.write_text(EXAMPLES[index])
    problem = go.load(path)
    assert isinstance(problem, cls), (kind, type(problem))
    for other_kind, other in KINDS:
        if other_kind != kind:
            assert not isinstance(problem, other), (kind, other_kind)
    res = run_cli("check", str(path))
    assert res.returncode == 0, res.stdout + res.stderr
    assert f"{path.name}: ok" in res.stdout, res.stdout
    assert "error" not in (res.stdout + res.stderr).lower(), res.stdout + res.stderr


@pytest.mark.parametrize("index,kind", [(i, k) for i, (k, _) in enumerate(KINDS)], ids=[k for k, _ in KINDS])
def test_every_key_of_an_example_has_a_comment(index: int, kind: str) -> None:
    """The brief of the examples: one comment per key, so a reader learns what each line means."""
    for line in EXAMPLES[index].splitlines():
        stripped = line.strip()
        if not stripped or stripped.startswith("#") or stripped.startswith("["):
            continue
        assert "=" in stripped and "#" in stripped.split("=", 1)[1], (kind, line)
