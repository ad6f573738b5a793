"""Names that become paths, and ``extends`` chains: a scenario's name or its parent
cannot take a run's output, or the reading, somewhere else.

From the third fault pass; each case runs what a user runs (the installed CLI, or pathctl's
functions) and checks what is left behind.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from pathctl.app.scenario import Scenario
from pathctl.exceptions import PathctlError
from tests.helpers import (
    assert_bad_input,
    run_cli,
    write_scenario,
)


def _files(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


# -- 1. names that become paths ---------------------------------------------------------------


@pytest.mark.parametrize("name", ["/tmp/pathctl-escape", "../../escape", "a/b", "..", ".hidden"])
def test_a_scenario_name_cannot_take_the_output_elsewhere(tmp_path, name):
    work = tmp_path / "deep" / "work"
    write_scenario(work / "s.toml", extends="default", name=name, simulation={"duration": 0.5})
    before = _files(tmp_path)
    done = run_cli("run", "s.toml", "--no-progress", cwd=work, timeout=120)
    assert_bad_input(done, "cannot name an output folder")
    assert _files(tmp_path) == before  # nothing written anywhere
    assert not Path("/tmp/pathctl-escape").exists()
    with pytest.raises(PathctlError, match="cannot name an output folder"):
        Scenario.load(work / "s.toml")


def test_ordinary_names_are_kept():
    for name in ("paper-on-sf", "my run", "rtr_helix.v2", "panda+tool"):
        assert Scenario({"name": name}).name == name


# -- 3. extends -------------------------------------------------------------------------------


def test_extends_cycles_are_refused_with_the_chain(tmp_path):
    write_scenario(tmp_path / "a.toml", extends="b.toml")
    write_scenario(tmp_path / "b.toml", extends="a.toml")
    write_scenario(tmp_path / "self.toml", extends="self.toml")
    write_scenario(tmp_path / "c1.toml", extends="c2.toml")
    write_scenario(tmp_path / "c2.toml", extends="sub/c3.toml")
    write_scenario(tmp_path / "sub" / "c3.toml", extends="../c1.toml")
    for name, chain in (
        ("a.toml", "a.toml -> b.toml -> a.toml"),
        ("self.toml", "self.toml -> self.toml"),
        ("c1.toml", "c1.toml -> c2.toml -> c3.toml -> c1.toml"),
    ):
        with pytest.raises(PathctlError, match="extends itself") as caught:
            Scenario.load(tmp_path / name)
        assert chain in str(caught.value)
        assert_bad_input(run_cli("run", name, cwd=tmp_path, timeout=60), "extends itself")


def test_a_file_named_like_a_shipped_scenario_may_extend_it_through_another(tmp_path):
    write_scenario(tmp_path / "default.toml", extends="middle.toml", simulation={"duration": 1.0})
    write_scenario(tmp_path / "middle.toml", extends="default", control={"Kk": 0.7})
    sc = Scenario.load(tmp_path / "default.toml")
    assert sc["control"]["Kk"] == 0.7 and sc["simulation"]["duration"] == 1.0


# -- 3. names read from files are shown on one line ---------------------------------------------


def test_a_newline_in_a_files_name_cannot_forge_a_second_error_line(tmp_path):
    """An SVG path id holding a newline and a fake ``pathctl: error:`` (and a tab, a carriage
    return): the error naming it stays one line, each shown as its escape."""
    (tmp_path / "d.svg").write_text(
        '<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="100mm"'
        ' viewBox="0 0 100 100"><path id="a&#10;pathctl: error: forged&#9;x&#13;y"'
        ' d="M 10 10 L 50 10"/></svg>'
    )
    (tmp_path / "t.toml").write_text(
        '[path]\ntype = "svg"\nfile = "d.svg"\npath = "nothere"\n', encoding="utf-8"
    )
    done = run_cli("run", "t.toml", "--no-plots", "--no-html", "--no-progress", cwd=tmp_path)
    assert_bad_input(done, "no path with id 'nothere'", "a\\npathctl: error: forged\\tx\\ry")
    assert done.stderr.count("pathctl: error:") == 2  # the real one, and the id shown in it


def test_one_line_escapes_every_line_break_and_control_character():
    """:func:`pathctl.exceptions.one_line` against the characters Unicode calls line and
    paragraph separators and controls: none is left, printable text (accents, CJK) is kept."""
    from pathctl.exceptions import one_line

    text = "é 中 a\nb\rc\td\x00e\x1bf\x7fg\x85h\u2028i\u2029j\u200bk"
    shown = one_line(text)
    assert shown.isprintable() and "é 中 a" in shown
    for escape in ("\\n", "\\r", "\\t", "\\x00", "\\x1b", "\\x7f", "\\u0085", "\\u2028", "\\u200b"):
        assert escape in shown
    assert one_line("plain text, 1.5 m") == "plain text, 1.5 m"


def test_a_scenario_of_the_wrong_shape_is_one_line(tmp_path):
    """``obstacles = 5`` and a TOML array nested 20,000 deep were tracebacks (a TypeError, a
    RecursionError): one line each, naming the key or the file."""
    (tmp_path / "o.toml").write_text("obstacles = 5\n")
    done = run_cli("run", "o.toml", "--no-plots", "--no-html", "--no-progress", cwd=tmp_path)
    assert_bad_input(done, "[[obstacles]] must be a list of tables, got int")
    (tmp_path / "deep.toml").write_text("a = " + "[" * 20_000 + "]" * 20_000 + "\n")
    done = run_cli("run", "deep.toml", "--no-plots", "--no-html", "--no-progress", cwd=tmp_path)
    assert_bad_input(done, "deep.toml nests its arrays or tables too deeply")
