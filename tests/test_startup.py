"""Start-up stays light: ``import tetherdyn`` loads no heavy dependency (SPEC 1 lazy loading),
yet every public name still resolves, and the CLI loads only the command it runs."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import tetherdyn

HEAVY = ("matplotlib", "xarray", "numba", "scipy.signal", "netCDF4")
SCIPY = ("scipy", "scipy.linalg", "scipy.optimize", "scipy.sparse", "scipy.special",
         "scipy.interpolate", "scipy.integrate", "threadpoolctl")
"""Each of these costs 0.1 s or more to import (scipy's array-API layer alone): the
quasi-static plan at zero acceleration is closed forms and needs none of them."""


def _loaded_after(code: str, heavy: tuple[str, ...] = HEAVY) -> list[str]:
    """The ``heavy`` modules in ``sys.modules`` after running ``code`` in a fresh
    interpreter."""
    probe = (f"import sys\n{code}\nimport json\n"
             f"print(json.dumps([m for m in {heavy!r} if m in sys.modules]))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True, env={"PATH": "", "EAGER_IMPORT": ""})
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_import_loads_no_heavy_dependency():
    assert _loaded_after("import tetherdyn") == []


@pytest.mark.parametrize("argv", [["--version"], ["plan", "--target-elevation", "12km",
                                                  "--rate", "1.2"]])
def test_cli_commands_load_no_heavy_dependency(argv):
    code = ("import contextlib, io\nfrom tetherdyn.cli import main\n"
            "with contextlib.suppress(SystemExit), contextlib.redirect_stdout(io.StringIO()):\n"
            f"    main({argv!r})")
    assert _loaded_after(code) == []


def _cli(argv: list[str]) -> str:
    return ("import contextlib, io\nfrom tetherdyn.cli import main\n"
            "with contextlib.suppress(SystemExit), contextlib.redirect_stdout(io.StringIO()):\n"
            f"    main({argv!r})")


@pytest.mark.parametrize("argv", [["--version"],
                                  ["plan", "--target-elevation", "12km", "--rate", "1.2"],
                                  ["plan", "--target-elevation", "3km", "--rate", "30",
                                   "--elements", "7", "--tether-mass", "2"]])
def test_version_and_plan_load_no_scipy(argv):
    """``plan`` at zero acceleration (closed forms) loads neither scipy nor threadpoolctl,
    nor the scenario reader and the model behind it."""
    heavy = (*HEAVY, *SCIPY, "tetherdyn.scenario", "tetherdyn.stability", "tetherdyn.model")
    assert _loaded_after(_cli(argv), heavy) == []


def test_plan_with_an_acceleration_loads_the_eigen_solver_when_used():
    """The nonsymmetric stiffness (an acceleration) needs the generalized eigen-solver
    and Brent's root: both load then, and the plan is printed."""
    code = _cli(["plan", "--target-elevation", "8km", "--rate", "1.2", "--acceleration",
                 "0.05"])
    assert _loaded_after(code, ("scipy.linalg", "scipy.optimize")) == ["scipy.linalg",
                                                                       "scipy.optimize"]


def test_every_public_name_resolves():
    missing = [name for name in tetherdyn.__all__ if getattr(tetherdyn, name, None) is None]
    assert missing == []
    assert set(tetherdyn.__all__) <= set(dir(tetherdyn))
    assert tetherdyn.simulate is tetherdyn.integrate.simulate
    assert tetherdyn.table1 is __import__("tetherdyn.system").system.table1


def test_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError):
        tetherdyn.definitely_not_a_name  # noqa: B018


def test_named_command_loads_only_itself():
    from tetherdyn.cli import COMMANDS, build_parser  # noqa: PLC0415 - the module under test

    def commands(argv):
        sub = next(a for a in build_parser(argv)._actions if a.dest == "command")
        return sorted(sub.choices)

    every = sorted(name.replace("_", "-") for name in COMMANDS)
    assert commands(None) == every                       # docs and --help: all of them
    assert commands(["--help"]) == every
    assert commands(["not-a-command"]) == every          # argparse lists the choices
    assert commands(["--version"]) == []
    assert commands(["plan", "--rate", "1.2"]) == ["plan"]
    assert commands(["case-study", "--help"]) == ["case-study"]


def test_statics_and_nonlinear_modules_load_only_what_they_use():
    """The statics and the nonlinear model load scipy's linear algebra and nothing else
    heavy at import: the interpolators (a deployment's or a wind table's), the root
    finders, ODE solvers, ``ambiance`` (the ISA tables) and xarray (a solution's dataset)
    load when first used."""
    lazy = ("scipy.interpolate", "scipy.optimize", "scipy.integrate", "ambiance",
            *HEAVY)
    assert _loaded_after("import tetherdyn.statics, tetherdyn.nonlinear, "
                         "tetherdyn.nlintegrate", lazy) == []


def test_equilibrium_command_does_not_load_numba(tmp_path):
    """`tetherdyn equilibrium` makes a handful of solves: the NumPy kernels finish first,
    so the compiled ones (numba, about 0.4 s and 100 MB) are not loaded unless
    TETHERDYN_KERNELS asks for them."""
    out = str(tmp_path)
    assert _loaded_after(_cli(["equilibrium", "--length", "3000", "--wind-speed", "10",
                               "-o", out, "-q"]), ("numba",)) == []
