"""One key vocabulary (issue 18, item 3): the same concept has the same key name and unit in every kind of file;
the te/le file's older names stay its shorthand; docs/contract.md's "Keys" table lists every key of every kind.

Guards against: an alias that loads to another value than the key it stands for; a file that gives both names of
one key and has one silently win; an error that names a key the file did not write; a key table that drifts from
the loaders.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from gearing_opt.shell.dispatch import load_any
from gearing_opt.files.section import ALIASES as SECTION_ALIASES
from gearing_opt.files.section import SCHEMA as SECTION
from gearing_opt.files.schema import ProblemError
from gearing_opt.files.surfaces import SCHEMA as SURFACES
from gearing_opt.files.wing import ALIASES as WING_ALIASES
from gearing_opt.files.wing import SCHEMA as WING

from ._cli_helpers import ROOT

COMPLIANT = ROOT / "problems" / "paper-ec-m0.08595-compliant.toml"
CONTROL_POWER = ROOT / "problems" / "objective-max-control-power.toml"
WING_FILE = ROOT / "problems" / "wing-uniform-aileron-le.toml"


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "p.toml"
    path.write_text(text)
    return path


def _renamed(text: str, table: str, old: str, new: str) -> str:
    """``text`` with key ``old`` of ``[table]`` renamed ``new`` (exactly one occurrence in that table)."""
    head, sep, body = text.partition(f"[{table}]\n")
    assert sep, table
    this, nxt, rest = body.partition("\n[")
    renamed, n = re.subn(rf"(?m)^{re.escape(old)}(\s*=)", rf"{new}\1", this)
    assert n == 1, (table, old)
    return head + sep + renamed + nxt + rest


def test_section_unit_named_keys_load_as_the_shorthand(tmp_path: Path) -> None:
    """Every alias of the compliant paper file's [actuators] loads to the same problem as its shorthand key."""
    text = COMPLIANT.read_text()
    new = text
    for alias, key in SECTION_ALIASES["actuators"].items():
        if re.search(rf"(?m)^{key}\s*=", text.partition("[actuators]\n")[2].partition("\n[")[0]):
            new = _renamed(new, "actuators", key, alias)
    assert new != text
    a, b = load_any(COMPLIANT), load_any(_write(tmp_path, new))
    assert a.actuators == b.actuators  # type: ignore[union-attr]


def test_held_deg_is_the_section_reference_deflection(tmp_path: Path) -> None:
    text = _renamed(CONTROL_POWER.read_text(), "schedule", "te_deflection_deg", "held_deg")
    a, b = load_any(CONTROL_POWER), load_any(_write(tmp_path, text))
    assert a.schedule.te_deflection == b.schedule.te_deflection  # type: ignore[union-attr]


def test_wing_alpha_deg_is_its_strip_incidence(tmp_path: Path) -> None:
    text = _renamed(WING_FILE.read_text(), "limits", "incidence_deg", "alpha_deg")
    a, b = load_any(WING_FILE), load_any(_write(tmp_path, text))
    assert a.limits == b.limits  # type: ignore[union-attr]


def test_both_names_of_one_key_are_refused(tmp_path: Path) -> None:
    text = COMPLIANT.read_text().replace("[actuators]\n", "[actuators]\nte_stiffness_Nm_per_rad = 0.5\n", 1)
    assert "te_stiffness =" in text
    with pytest.raises(ProblemError) as exc:
        load_any(_write(tmp_path, text))
    (line,) = [x for x in str(exc.value).splitlines() if "te_stiffness_Nm_per_rad" in x]
    assert "te_stiffness" in line.replace("te_stiffness_Nm_per_rad", "") and "one of them" in line


def test_a_bad_value_is_named_as_written(tmp_path: Path) -> None:
    text = _renamed(COMPLIANT.read_text(), "actuators", "te_stiffness", "te_stiffness_Nm_per_rad")
    text = re.sub(r"(?m)^te_stiffness_Nm_per_rad\s*=.*$", "te_stiffness_Nm_per_rad = -3.0", text)
    with pytest.raises(ProblemError, match=r"\[actuators\] te_stiffness_Nm_per_rad = -3"):
        load_any(_write(tmp_path, text))


def _contract_keys() -> dict[tuple[str, str], tuple[set[str], str]]:
    """(table, key) -> (kinds, also-written cell) from docs/contract.md's "Keys" table."""
    text = (ROOT / "docs" / "contract.md").read_text()
    body = text.split("### Keys\n", 1)[1].split("\n### ", 1)[0]
    rows: dict[tuple[str, str], tuple[set[str], str]] = {}
    for line in body.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 6 or not cells[1].startswith("`"):
            continue
        table = {"top level": "", "[[surface]]": "surface"}.get(cells[0], cells[0].strip("[]"))
        rows[(table, cells[1].strip("`"))] = ({k.strip() for k in cells[2].split(",")}, cells[5])
    return rows


@pytest.mark.parametrize("kind,schema,aliases", [("section", SECTION, SECTION_ALIASES), ("surfaces", SURFACES, {}),
                                                 ("wing", WING, WING_ALIASES)])
def test_the_contract_lists_every_key(kind: str, schema: dict, aliases: dict) -> None:
    rows = _contract_keys()
    for table, fields in schema.items():
        for key in fields:
            assert (table, key) in rows, (kind, table, key)
            assert kind in rows[(table, key)][0], (kind, table, key)
        for alias, key in (aliases.get(table) or {}).items():
            assert f"`{alias}` ({kind})" in rows[(table, key)][1], (kind, table, alias)
    listed = {k for k, (kinds, _) in rows.items() if kind in kinds}
    assert listed == {(t, k) for t, f in schema.items() for k in f}, kind


def test_a_stiffness_given_by_its_unit_name_is_stated(tmp_path: Path) -> None:
    """The unit-named stiffness is a stated stiffness: no 'taken as rigid' warning, and go.replace_problem keeps it
    (problem_to_dict writes what the file stated)."""
    import gearing_opt as go
    from gearing_opt.files.section import problem_warnings

    text = _renamed(COMPLIANT.read_text(), "actuators", "te_stiffness", "te_stiffness_Nm_per_rad")
    p = load_any(_write(tmp_path, text))
    assert p.unstated_stiffness == ()  # type: ignore[union-attr]
    assert not [w for w in problem_warnings(p) if "taken as rigid" in w]  # type: ignore[arg-type]
    q = go.replace_problem(p, name="renamed")
    assert q.actuators.te_stiffness == p.actuators.te_stiffness  # type: ignore[union-attr]


def test_the_paper_defaults_are_named_by_check(tmp_path: Path) -> None:
    """A te/le file that leaves out [aero] source or the chord fractions gets the paper's (Tables 1-2): check says
    so, one line each; stated, nothing is said."""
    from gearing_opt.files.section import problem_warnings

    text = COMPLIANT.read_text()
    stated = [w for w in problem_warnings(load_any(COMPLIANT)) if "the paper's" in w]  # type: ignore[arg-type]
    assert stated == []
    bare = re.sub(r"(?m)^(le|te)_chord_fraction\s*=.*\n", "", text)
    bare = re.sub(r'(?m)^source\s*=\s*"paper-numerical"\s*\n', "", bare)
    lines = [w for w in problem_warnings(load_any(_write(tmp_path, bare))) if "the paper's" in w]  # type: ignore[arg-type]
    assert [w.split("warning: no ")[1].split(":")[0] for w in lines] == [
        "[aero] source", "[section] le_chord_fraction", "[section] te_chord_fraction"]


def test_a_key_every_kind_shares_has_one_definition() -> None:
    """A key that two or three kinds share is one Field (one check, range, default and message), not a copy per
    loader (issue 18: one vocabulary); the te/le te_deflection_deg is the held_deg of the others."""
    shared = [("", "name"), ("", "description"), ("limits", "le_incidence_deg"), ("limits", "q_margin"),
              ("limits", "flutter_margin"), ("schedule", "points"), ("schedule", "between_points")]
    for table, key in shared:
        assert SECTION[table][key] is SURFACES[table][key] is WING[table][key], (table, key)
    for table, key in [("section", "chord"), ("section", "air_density"), ("limits", "alpha_deg"),
                       ("limits", "cl_max"), ("limits", "torque"), ("limits", "divergence_margin"),
                       ("limits", "flutter_lambda"), ("schedule", "lambda"), ("schedule", "velocity_m_s"),
                       ("schedule", "target"), ("schedule", "deflection_rate_deg")]:
        assert SECTION[table][key] is SURFACES[table][key], (table, key)
    assert SECTION["schedule"]["te_deflection_deg"] is SURFACES["schedule"]["held_deg"] is WING["schedule"]["held_deg"]
    assert WING["limits"]["incidence_deg"] is WING["limits"]["tip_twist_deg"] is SECTION["limits"]["alpha_deg"]
    for key in ("source", "cl_alpha", "hinge_source"):
        assert SURFACES["aero"][key] is WING["aero"][key], key
