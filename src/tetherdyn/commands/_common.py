"""Options and checks shared by several subcommands (one spelling, one message)."""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import re
import sys
import warnings
from pathlib import Path

from ..errors import InputError


def add_mesh_option(p: argparse.ArgumentParser) -> None:
    """``--mesh N``: number of finite elements, overriding the scenario's."""
    p.add_argument("--mesh", type=int, default=None, metavar="N",
                   help="number of finite elements instead of the scenario's")


def add_quiet_option(p: argparse.ArgumentParser, what: str = "no progress bar, no summary"):
    """``--quiet`` / ``-q`` (also spelt ``--no-progress``)."""
    p.add_argument("--quiet", "-q", "--no-progress", dest="quiet", action="store_true",
                   help=what)


def check_positive(option: str, value: int | None) -> None:
    """Raise a one-line :class:`InputError` unless ``value`` is None or >= 1."""
    if value is not None and value < 1:
        raise InputError(f"{option} must be a positive integer, got {value}")


def check_range(option: str, values, lo: float, hi: float, unit: str, why: str) -> None:
    """Refuse, in one line, a value of ``option`` outside ``[lo, hi]`` [``unit``],
    saying ``why`` the upper bound is there."""
    for x in ([values] if isinstance(values, int | float) else list(values)):
        x = float(x)
        if not x >= lo:  # also NaN
            raise InputError(f"{option} must be at least {lo:g} {unit}, got {x:g} {unit}")
        if x > hi:
            raise InputError(f"{option} {x:g} {unit} is above {hi:g} {unit}: {why}")


_UNITS = {
    "m": {"m": 1.0, "km": 1e3},
    "N": {"N": 1.0, "kN": 1e3, "MN": 1e6},
    "m/s": {"m/s": 1.0, "km/h": 1 / 3.6},
    "m/s^2": {"m/s^2": 1.0, "m/s2": 1.0},
    "kg": {"kg": 1.0, "t": 1e3},
    "kg/m": {"kg/m": 1.0},
}


def parse_quantity(text: str, unit: str, option: str) -> float:
    """``"12km"`` -> 12000.0 (SI ``unit``); a bare number is taken in ``unit``."""
    m = re.fullmatch(r"\s*([-+]?[0-9.]+(?:[eE][-+]?[0-9]+)?)\s*([A-Za-z/^0-9]*)\s*", str(text))
    if not m:
        raise InputError(f"{option}: cannot read {text!r} as a number with a unit")
    try:
        x = float(m.group(1))
    except ValueError:
        raise InputError(f"{option}: cannot read {text!r} as a number") from None
    suffix = m.group(2)
    if not suffix:
        return x
    table = _UNITS.get(unit, {unit: 1.0})
    if suffix not in table:
        raise InputError(f"{option}: unit {suffix!r} not understood; use one of "
                         + ", ".join(table))
    return x * table[suffix]


def parse_quantities(items: list[str], unit: str, option: str) -> list[float]:
    """Values in SI ``unit`` from ``items``: quantities (``"9km"``) or ranges
    ``START:STOP:STEP`` (``"1km:9km:500m"``, both ends included when on the step)."""
    out: list[float] = []
    for item in items:
        for text in str(item).replace(",", " ").split():
            parts = text.split(":")
            if len(parts) == 1:
                out.append(parse_quantity(text, unit, option))
                continue
            if len(parts) != 3:
                raise InputError(f"{option}: {text!r} is neither a value nor "
                                 "START:STOP:STEP")
            a, b, step = (parse_quantity(x, unit, option) for x in parts)
            if step <= 0 or b < a:
                raise InputError(f"{option}: range {text!r} needs START <= STOP and STEP > 0")
            count = int(math.floor((b - a) / step * (1 + 1e-12))) + 1
            out.extend(a + step * k for k in range(count))
    if not out:
        raise InputError(f"{option}: no values given")
    return out


@contextlib.contextmanager
def one_line_warnings():
    """Show warnings of the numerics as ``tetherdyn: warning: ...`` lines (once each)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield
    seen = set()
    for w in caught:
        msg = str(w.message)
        if msg not in seen:
            seen.add(msg)
            print(f"tetherdyn: warning: {msg}", file=sys.stderr)


# ------------------------------------------------------------------ the output rule
OUTPUT_ROOT = Path("tetherdyn-out")
"""Where every command writes by default: ``./tetherdyn-out/<scenario name>/``."""

OUTPUT_RULE = (
    "Output: every command that writes files writes them into -o/--out DIR, by default "
    "./tetherdyn-out/<scenario name>/ (./tetherdyn-out/<command>/ for a command run "
    "without a scenario), with files named by what they hold; nothing is written beside "
    "the scenario file or into the installed package. SCENARIO is a scenario file or the "
    "name of a packaged scenario (tetherdyn scenarios list). An existing file is replaced "
    "only with --overwrite, and is found before any computation (each file is written to "
    "a temporary file in the same folder and renamed when complete, so a failed or "
    "interrupted run keeps the earlier file); an input of the run (the scenario, its "
    "tables) is never written, nor one path twice; devices, FIFOs and symbolic links are "
    "refused (links are not followed)."
)
"""The output rule, said in ``tetherdyn --help`` and by each command's ``-o`` help."""

_FILE_SUFFIXES = {".nc", ".csv", ".png", ".pdf", ".svg", ".html", ".txt", ".json"}
_PACKAGE_DIR = Path(__file__).resolve().parent.parent


def add_output_option(p: argparse.ArgumentParser, files: str, *,
                      default: str = "<scenario name>") -> None:
    """``-o/--out DIR``: the output folder (default ``./tetherdyn-out/<default>/``);
    ``files`` names what is written there. Also ``--overwrite`` and the budget options
    (:func:`add_budget_options`): every command that writes files computes them."""
    p.add_argument("-o", "--out", type=Path, default=None, metavar="DIR", dest="out",
                   help=f"output folder (default: ./{OUTPUT_ROOT}/{default}/); writes "
                        f"{files}")
    p.add_argument("--overwrite", action="store_true",
                   help="replace files of an earlier run (without it an existing file is "
                        "an error, found before any computation)")
    add_budget_options(p)


NEGATIVE_VALUE = re.compile(r"^-\.?[0-9]")
"""An argument read as a value, not an option: a minus sign then a digit (``-5km``,
``-1m/s``, ``-.5``, ``-1e3``)."""


def accept_negative_values(p: argparse.ArgumentParser) -> None:
    """Let ``p`` take negative quantities with a unit as option values
    (``--acceleration -0.1m/s^2``): argparse alone takes only bare negative numbers
    (``-5``, ``-.5``) and reads ``-5km`` as an unknown option. No option of tetherdyn
    starts with a minus sign and a digit, so such an argument is always a value."""
    p._negative_number_matcher = NEGATIVE_VALUE  # argparse's own test of a negative number


def add_budget_options(p: argparse.ArgumentParser) -> None:
    """``--max-memory SIZE`` and ``--max-work OPS``: the budget of one analysis
    (:mod:`tetherdyn.limits`); a run estimated beyond it is refused before it starts,
    with the estimate and the setting to change. Also :func:`accept_negative_values`."""
    accept_negative_values(p)
    g = p.add_argument_group("limits (a run estimated beyond them is refused before it "
                             "starts, with the estimate)")
    g.add_argument("--max-memory", metavar="SIZE", default=None,
                   help="memory one analysis may hold: 2GB, 500MiB, 8G (binary), bytes "
                        "(default: $TETHERDYN_MAX_MEMORY, else half the free memory)")
    g.add_argument("--max-work", metavar="OPS", default=None,
                   help="elementary operations one analysis may do, about 1e9 a second "
                        "(default: $TETHERDYN_MAX_WORK, else 4e12, about an hour)")


def _parse_work(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        x = math.nan
    if not (math.isfinite(x) and x > 0):
        raise InputError(f"--max-work {text!r}: give a positive number of operations, "
                         "e.g. 1e12")
    return x


@contextlib.contextmanager
def _budget_of(args: argparse.Namespace):
    """The budget of ``--max-memory`` / ``--max-work`` for the body (and, through the
    environment, for worker processes it starts); refusals name the options."""
    from .. import limits  # noqa: PLC0415
    text_m, text_w = getattr(args, "max_memory", None), getattr(args, "max_work", None)
    mem = None if text_m is None else limits.parse_bytes(text_m, "--max-memory")
    work = None if text_w is None else _parse_work(text_w)
    env = {"TETHERDYN_MAX_MEMORY": None if mem is None else repr(mem),
           "TETHERDYN_MAX_WORK": None if work is None else repr(work)}
    old = {k: os.environ.get(k) for k in env}
    try:
        for k, v in env.items():
            if v is not None:
                os.environ[k] = v
        with limits.budget(max_memory=mem, max_work=work,
                           names=("--max-memory", "--max-work")):
            yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def scenario_text(scenario) -> str | None:
    """The text of the file a scenario (or a scenario path or packaged name) was read
    from, kept in the datasets a command writes (``scenario_text``); None without one."""
    if scenario is None:
        return None
    from ..scenario import Scenario, find_scenario  # noqa: PLC0415 - on demand
    if isinstance(scenario, Scenario):
        return scenario.text
    p = find_scenario(str(scenario))
    return p.read_text(encoding="utf-8") if p.is_file() else None


def check_outputs(*paths: Path | None) -> None:
    """Refuse, before any computation, the files a run will write when one exists
    (without ``--overwrite``), is an input of the run, is not a regular file, is a
    symbolic link or is named twice (:func:`tetherdyn.results.check_target`); None
    entries are skipped. Inside :func:`writes_files`, which calls it with the paths
    the command's ``outputs`` function plans."""
    from ..results import OutputError, check_target  # noqa: PLC0415
    seen: dict[str, Path] = {}
    for p in paths:
        if p is None:
            continue
        real = os.path.realpath(p)
        if real in seen:
            raise OutputError(f"cannot write {p}: two outputs of this run would both be "
                              f"written to it ({seen[real]} and {p}); give them different "
                              "names")
        seen[real] = Path(p)
        check_target(p, claim=False)


def _run_scenarios(args: argparse.Namespace) -> list[tuple[Path, object]]:
    """``(file, scenario or None)`` of each scenario file the command line names
    (``None``: unreadable, left to the command to report)."""
    given = getattr(args, "scenario", None)
    names = list(getattr(args, "scenarios", None) or [])
    if given is not None:
        names += list(given) if isinstance(given, list | tuple) else [given]
    if not names:
        return []
    from ..scenario import find_scenario, load_scenario  # noqa: PLC0415 - on demand
    out: list[tuple[Path, object]] = []
    for name in names:
        p = find_scenario(name)
        if not p.is_file():
            continue
        try:
            sc = load_scenario(p)
        except Exception:  # the command reports it
            sc = None
        out.append((p, sc))
    return out


def run_inputs(args: argparse.Namespace,
               scenarios: list[tuple[Path, object]] | None = None) -> list[Path]:
    """The files a command run reads: its scenario file(s) and the tables they name
    (``path`` keys outside ``[output]``); unreadable scenarios are left to the command."""
    out: list[Path] = []
    for p, sc in _run_scenarios(args) if scenarios is None else scenarios:
        out.append(p)
        if sc is None:
            continue
        for sec, values in sc.values.items():
            if sec == "output":
                continue
            out.extend(v for v in values.values() if isinstance(v, Path))
    return out


MODEL_SECTIONS = ("system", "deployment", "mesh", "model", "atmosphere", "lift", "tether")
"""The sections describing the tether system and its deployment (every scenario command
reads them)."""

RUN_SECTIONS = ("integrator", "initial", "events")
"""The sections of a time integration."""


def unused_lines(args: argparse.Namespace, uses: tuple[str, ...],
                 scenarios: list[tuple[Path, object]] | None = None) -> list[str]:
    """One warning per scenario naming the sections it gives that the command (which
    reads the sections ``uses``) ignores
    (:meth:`~tetherdyn.scenario.Scenario.unused_sections`)."""
    out = []
    for p, sc in _run_scenarios(args) if scenarios is None else scenarios:
        unused = sc.unused_sections(uses) if sc is not None else []
        if unused:
            names = ", ".join(f"[{name}]" for name in unused)
            verb = "is" if len(unused) == 1 else "are"
            out.append(f"{p}: {names} {verb} not used by `tetherdyn "
                       f"{getattr(args, 'command', None) or 'this command'}` (ignored)")
    return out


@contextlib.contextmanager
def _reporting_unused(args: argparse.Namespace, uses: tuple[str, ...] | None,
                      scenarios: list[tuple[Path, object]] | None = None):
    """Say the sections the command ignores (:func:`unused_lines`) once the body has
    run, in warning lines; not when it raises (a refused run keeps its one line)."""
    lines = [] if uses is None else unused_lines(args, uses, scenarios)
    yield
    for line in lines:
        _say_warning(line)


def _say_warning(message: str) -> None:
    print(f"tetherdyn: warning: {message}", file=sys.stderr)


@contextlib.contextmanager
def _terminate_on_signals():
    """SIGTERM and SIGHUP raise :class:`~tetherdyn.results.Interrupted` (a
    ``KeyboardInterrupt``) so the writers and worker pools clean up on the way out."""
    import signal  # noqa: PLC0415
    import threading  # noqa: PLC0415

    from ..results import Interrupted  # noqa: PLC0415

    def handler(signum, frame):
        raise Interrupted(signum)

    old = {}
    if threading.current_thread() is threading.main_thread():
        for name in ("SIGTERM", "SIGHUP"):
            s = getattr(signal, name, None)
            if s is not None and signal.getsignal(s) not in (signal.SIG_IGN, None):
                old[s] = signal.signal(s, handler)
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def writes_files(run, *, outputs=None, uses: tuple[str, ...] | None = None,
                 extra_inputs=None):
    """Wrap a command's ``run(args)`` in the output rule: the write policy of
    :func:`tetherdyn.results.write_policy` (``--overwrite``, the run's inputs, each path
    once, one-line warnings), SIGTERM/SIGHUP handling (exit status 128 + signal) and
    the budget of ``--max-memory`` / ``--max-work``.

    ``outputs(args)``, if given, returns the paths the run will write: they are checked
    (:func:`check_outputs`) before ``run`` starts, so an existing file is refused before
    any computation. ``uses``, if given, are the scenario sections the command reads:
    the others a scenario gives are reported in one warning line after the run
    (:func:`unused_lines`; a failed run says only its error). ``extra_inputs(args,
    scenarios)``, if given, returns more files the run reads (never written)."""
    import functools  # noqa: PLC0415

    @functools.wraps(run)
    def wrapper(args: argparse.Namespace) -> int:
        from ..results import Interrupted, write_policy  # noqa: PLC0415
        scenarios = _run_scenarios(args)
        try:
            with _terminate_on_signals(), _budget_of(args), write_policy(
                    overwrite=bool(getattr(args, "overwrite", False)),
                    inputs=[*run_inputs(args, scenarios),
                            *(extra_inputs(args, scenarios) if extra_inputs else ())],
                    warn=_say_warning,
                    exit_on_second_signal=True), _reporting_unused(args, uses, scenarios):
                if outputs is not None:
                    check_outputs(*outputs(args))
                return run(args)
        except Interrupted as exc:
            print(f"tetherdyn: interrupted ({exc})", file=sys.stderr)
            return 128 + exc.signum

    return wrapper


def within_budget(run, *, uses: tuple[str, ...] | None = None):
    """Wrap the ``run(args)`` of a command that writes no file: the budget of
    ``--max-memory`` / ``--max-work`` (:func:`add_budget_options`) and, with ``uses``,
    the report of the scenario sections it ignores (as :func:`writes_files`)."""
    import functools  # noqa: PLC0415

    @functools.wraps(run)
    def wrapper(args: argparse.Namespace) -> int:
        with _budget_of(args), _reporting_unused(args, uses):
            return run(args)

    return wrapper


def scenario_name(scenario) -> str:
    """The name of a scenario argument (file stem or packaged name)."""
    name = Path(str(scenario)).name
    return name[:-5] if name.endswith(".toml") else name


def output_folder(out: Path | None, name: str) -> Path:
    """The output folder: ``out``, or ``./tetherdyn-out/<name>/`` (the writers create
    it with the first file, so a run that fails early leaves nothing behind).

    Refuses a path that is an existing file or reads as a file name (``-o run.nc``: the
    files are named by the command) and a folder inside the installed package."""
    folder = Path(out) if out is not None else OUTPUT_ROOT / name
    if folder.exists() and not folder.is_dir():
        raise InputError(f"-o/--out {folder}: is a file; -o/--out names the output folder")
    if not folder.exists() and folder.suffix.lower() in _FILE_SUFFIXES:
        raise InputError(f"-o/--out {folder}: -o/--out names the output folder, not a file "
                         "(the files are named by what they hold); e.g. -o "
                         f"{folder.parent / folder.stem}")
    resolved = folder.resolve()
    if resolved == _PACKAGE_DIR or _PACKAGE_DIR in resolved.parents:
        raise InputError(f"-o/--out {folder}: refusing to write into the installed package "
                         f"({_PACKAGE_DIR}); choose a folder of your own")
    return folder


def print_written(*paths) -> None:
    """One ``wrote PATH`` line per file written (on stdout)."""
    for path in paths:
        print(f"wrote {path}")


def add_scenario_argument(p: argparse.ArgumentParser, *, nargs: str | None = None,
                          help: str = "scenario file or packaged scenario name") -> None:
    """The positional ``SCENARIO`` (a file, or a packaged scenario's name)."""
    kw = {} if nargs is None else {"nargs": nargs}
    p.add_argument("scenario", type=Path, metavar="SCENARIO", help=help, **kw)
