"""A fuzzer over scenario tables and ``--set`` strings: whatever a user writes, pathctl either runs
it or refuses it with a :class:`PathctlError` (exit 2, one line, nothing written) — never another
exception, a hang or a NaN."""

from __future__ import annotations

import io
import math
from contextlib import redirect_stderr, redirect_stdout

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pathctl.app.cli import main
from pathctl.app.scenario import Scenario, _merge, _read
from pathctl.app.schema import SECTIONS
from pathctl.exceptions import PathctlError

#: Every key a section may hold: its own and those of every kind its registry knows.
KEYS = {
    name: sorted({k.name for k in s.fixed()} | (s.registry.all_keys() if s.registry else set()))
    for name, s in SECTIONS.items()
}
SELECTORS = {
    name: (s.registry.selector, s.registry.names()) for name, s in SECTIONS.items() if s.registry
}

numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**12), 10**12),
    st.sampled_from([0, 1, -1, 0.5, 2.0, 1e-9, 1e9, 3, 7]),
)
scalars = st.one_of(numbers, st.booleans(), st.text(max_size=6))
values = st.one_of(
    scalars,
    st.lists(numbers, max_size=8),
    st.lists(st.lists(numbers, max_size=4), max_size=4),
    st.lists(st.text(max_size=5), max_size=3),
)


@st.composite
def scenario_tables(draw):
    cfg: dict = {}
    for section in draw(st.lists(st.sampled_from(sorted(KEYS)), max_size=4, unique=True)):
        table = {}
        if section in SELECTORS and draw(st.booleans()):
            key, names = SELECTORS[section]
            table[key] = draw(st.sampled_from(names))
        for key in draw(st.lists(st.sampled_from(KEYS[section]), max_size=3, unique=True)):
            table[key] = draw(values)
        cfg[section] = table
    if draw(st.integers(1, 10)) == 10:  # now and then a section that does not exist
        cfg[draw(st.text(min_size=1, max_size=5))] = draw(values)
    cfg.setdefault("simulation", {})["duration"] = 0.05
    return _merge(_read("default"), cfg)  # on top of a scenario that runs


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenario_tables())
def test_any_scenario_table_builds_or_is_refused_cleanly(cfg):
    try:
        built = Scenario(cfg).build()
    except PathctlError as exc:
        assert str(exc) and "\n" not in str(exc).strip()
        return
    assert math.isfinite(built.s0)


def _toml_text() -> st.SearchStrategy[str]:
    atoms = st.one_of(
        st.sampled_from(["1", "-1", "0", "1e9", "nan", "inf", "-inf", "true", '"x"', '"auto"']),
        st.sampled_from(["[1, 2]", "[0.0]", '["a", "b"]', "[[1, 0], [0, 1]]", "[", "]", '"']),
        st.text(alphabet="0123456789.,-e[]\"' abcxyz", max_size=8),
    )
    return atoms


@st.composite
def set_strings(draw):
    section = draw(st.sampled_from([*sorted(KEYS), "nope"]))
    keys = KEYS.get(section, ["x"])
    key = draw(st.one_of(st.sampled_from(keys), st.text(alphabet="abcxyz_.", max_size=4)))
    sep = draw(st.sampled_from(["=", "=", "=", "", "=="]))
    return f"{section}.{key}{sep}{draw(_toml_text())}"


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(set_strings(), min_size=1, max_size=3))
def test_any_set_string_runs_or_exits_2_writing_nothing(tmp_path_factory, sets):
    out = tmp_path_factory.mktemp("fuzz")
    argv = ["run", *[a for s in sets for a in ("--set", s)], "--set", "simulation.duration=0.05"]
    argv += ["--no-plots", "--no-html", "--no-progress", "--out", str(out / "o")]
    err = io.StringIO()
    with redirect_stdout(io.StringIO()), redirect_stderr(err):
        code = main(argv)
    assert code in (0, 1, 2)
    if code == 2:
        lines = err.getvalue().strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("pathctl: error:")
        written = [p for p in (out / "o").rglob("*")] if (out / "o").exists() else []
        assert written == []
