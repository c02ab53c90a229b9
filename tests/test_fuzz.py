"""Property-based fuzzing of the scenario reader: mutated packaged scenarios either load
and build, or raise a :class:`~tetherdyn.errors.TetherdynError` of one short line.

The normal suite runs a few dozen examples (a few seconds); ``make fuzz`` runs many more
(``TETHERDYN_FUZZ_EXAMPLES``, default there 2000).
"""

from __future__ import annotations

import copy
import os
import tomllib
import warnings
from pathlib import Path

import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import tetherdyn as td  # noqa: E402
from tetherdyn import limits  # noqa: E402
from tetherdyn.errors import TetherdynError  # noqa: E402
from tetherdyn.scenario import scenario_from_dict  # noqa: E402

FOLDER = Path(td.__file__).parent / "scenarios"
SCENARIOS = {p.name: tomllib.loads(p.read_text()) for p in sorted(FOLDER.glob("*.toml"))}
EXAMPLES = int(os.environ.get("TETHERDYN_FUZZ_EXAMPLES", "40"))

ODD_VALUES = st.one_of(
    st.none(), st.booleans(), st.integers(-10**12, 10**12), st.floats(allow_nan=True),
    st.text(max_size=12), st.lists(st.floats(-1e6, 1e6), max_size=4),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=2),
    st.sampled_from(["table1", "mode", "hold", "gauss4", "central", "paper", "uniform"]),
)


@st.composite
def mutated(draw):
    name = draw(st.sampled_from(sorted(SCENARIOS)))
    data = copy.deepcopy(SCENARIOS[name])
    for _ in range(draw(st.integers(1, 4))):
        sections = [s for s in data if isinstance(data[s], dict)]
        if not sections:
            break
        sec = draw(st.sampled_from(sections))
        keys = sorted(data[sec])
        op = draw(st.sampled_from(["scale", "sign", "type", "delete", "duplicate", "rename",
                                   "move", "section"]))
        if not keys and op not in ("section",):
            continue
        key = draw(st.sampled_from(keys)) if keys else None
        if op == "scale" and isinstance(data[sec][key], int | float) \
                and not isinstance(data[sec][key], bool):
            was_int = isinstance(data[sec][key], int)
            data[sec][key] = float(data[sec][key]) * 10.0 ** draw(st.integers(-320, 300))
            if was_int and draw(st.booleans()):
                data[sec][key] = int(min(abs(data[sec][key]), 1e18))
        elif op == "sign" and isinstance(data[sec][key], int | float):
            data[sec][key] = -data[sec][key]
        elif op == "type":
            data[sec][key] = draw(ODD_VALUES)
        elif op == "delete":
            del data[sec][key]
        elif op == "duplicate":
            other = draw(st.sampled_from(sections))
            data[other][key] = copy.deepcopy(data[sec][key])
        elif op == "rename":
            new = draw(st.sampled_from([key.upper(), key[:-1], key + "_x", key.title()]))
            data[sec][new] = data[sec].pop(key)
        elif op == "move":
            other = draw(st.sampled_from(sorted(td.scenario._SECTIONS)))
            data.setdefault(other, {})
            if isinstance(data[other], dict):
                data[other][key] = data[sec].pop(key)
        elif op == "section":
            data[draw(st.sampled_from([sec.upper(), sec + "s", "wind", "stability"]))] = \
                data.pop(sec) if draw(st.booleans()) else {}
        data = {k: v for k, v in data.items() if v is not None}
    return name, data


@settings(max_examples=EXAMPLES, deadline=None, derandomize=EXAMPLES <= 100,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(mutated())
def test_mutated_scenarios_load_and_build_or_raise_tetherdyn_errors(case):
    name, data = case
    with limits.budget(max_memory=32 * 2**20, max_work=1e9), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            sc = scenario_from_dict(data, folder=FOLDER, source=name)
            tether = sc.build()
            sc.integrator_options(tether.deployment)
        except TetherdynError as exc:
            msg = str(exc)
            assert "\n" not in msg and len(msg) < 300, msg
