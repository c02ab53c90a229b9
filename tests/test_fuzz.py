"""Property-based fuzzing of the scenario reader: mutated packaged scenarios either load
and build, or raise a :class:`~tetherdyn.errors.TetherdynError` of one short line.

The normal suite runs a few dozen examples, derandomized (a fraction of a second).
``make fuzz`` runs ``TETHERDYN_FUZZ_EXAMPLES`` (default there 100000) in chunks of
``TETHERDYN_FUZZ_CHUNK`` (5000) examples, each a test of its own with its own seed
(``TETHERDYN_FUZZ_SEED`` + chunk number, so a run is reproducible and a new seed covers
new ground), spread over the cores by pytest-xdist; ``--hypothesis-show-statistics``
tells how many examples loaded and how many were refused, by error type.
"""

from __future__ import annotations

import copy
import os
import tomllib
import warnings
from collections import Counter
from pathlib import Path

import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, event, given, seed, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import tetherdyn as td  # noqa: E402
from tetherdyn import limits  # noqa: E402
from tetherdyn.errors import TetherdynError  # noqa: E402
from tetherdyn.scenario import scenario_from_dict  # noqa: E402

FOLDER = Path(td.__file__).parent / "scenarios"
SCENARIOS = {p.name: tomllib.loads(p.read_text()) for p in sorted(FOLDER.glob("*.toml"))}
EXAMPLES = int(os.environ.get("TETHERDYN_FUZZ_EXAMPLES", "40"))
CHUNK = int(os.environ.get("TETHERDYN_FUZZ_CHUNK", "5000"))
SEED = int(os.environ.get("TETHERDYN_FUZZ_SEED", "0"))
CHUNKS = max(1, -(-EXAMPLES // CHUNK))

ODD_VALUES = st.one_of(
    st.none(), st.booleans(), st.integers(-10**12, 10**12), st.floats(allow_nan=True),
    st.text(max_size=12), st.lists(st.floats(-1e6, 1e6), max_size=4),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=2),
    st.sampled_from(["table1", "mode", "hold", "gauss4", "central", "paper", "uniform"]),
)

EDGE_VALUES = st.sampled_from([
    0, 1, -1, 2, 3, 0.0, -0.0, 1e-308, 5e-324, -5e-324, 1e308, -1e308, float("inf"),
    float("-inf"), float("nan"), 2**31, 2**53 + 1, 2**63 - 1, -(2**63), 10**30, 0.5, 1e-9,
    "", " ", "0", "1e3", "nan", "none", "NONE", "../x.csv", "/dev/null", "/", ".", "x.csv",
    [], [0.0], [1.0, 1.0], [-1.0, 0.0, 1.0], [[1.0]], [float("nan")], {}, {"a": 1},
    True, False,
])
"""Values at the edges of what the numerics and the readers take."""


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
        op = draw(st.sampled_from(["scale", "sign", "type", "edge", "edge", "swap", "delete",
                                   "duplicate", "rename", "move", "section"]))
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
        elif op == "edge":
            data[sec][key] = draw(EDGE_VALUES)
        elif op == "swap":
            other = draw(st.sampled_from(keys))
            data[sec][key], data[sec][other] = data[sec][other], data[sec][key]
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


OUTCOMES: Counter = Counter()
"""How the examples of this process ended (printed by each chunk: ``pytest -rP``)."""


STATICS_SECTIONS = ("wind", "tether", "lift", "atmosphere", "envelope")
"""Sections of the statics: a scenario giving one also builds its statics problem."""


def load_and_build(case) -> None:
    """Load ``case`` and build its model (the linear tether and its run options; the
    nonlinear model for ``[model] kind = "nonlinear"``; the statics problem and its wind
    when a section of the statics is given): either it works or one short line of a
    tetherdyn error type says why (any other exception fails the test)."""
    name, data = case
    with limits.budget(max_memory=32 * 2**20, max_work=1e9), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            sc = scenario_from_dict(data, folder=FOLDER, source=name)
            tether = sc.build()
            sc.integrator_options(tether.deployment)
            if sc["model"]["kind"] == "nonlinear":
                sc.build_nonlinear()
            if any(sec in sc for sec in STATICS_SECTIONS):
                sc.build_statics()
                sc.build_statics_wind()
        except TetherdynError as exc:
            msg = str(exc)
            assert "\n" not in msg and len(msg) < 300, msg
            outcome = f"refused: {type(exc).__name__}"
        else:
            outcome = "loaded and built"
    event(outcome)
    OUTCOMES[outcome] += 1


@pytest.mark.parametrize("chunk", range(CHUNKS))
def test_mutated_scenarios_load_and_build_or_raise_tetherdyn_errors(chunk):
    count = min(CHUNK, EXAMPLES - chunk * CHUNK) if EXAMPLES > CHUNK else EXAMPLES
    short = EXAMPLES <= 100                  # the normal suite: the same examples each run
    test = settings(max_examples=count, deadline=None, derandomize=short, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.differing_executors])(
        given(mutated())(load_and_build))
    OUTCOMES.clear()
    (test if short else seed(SEED + chunk)(test))()
    print(f"chunk {chunk} (seed {SEED + chunk}): {sum(OUTCOMES.values())} examples, "
          + ", ".join(f"{k} {v}" for k, v in sorted(OUTCOMES.items())))
