"""Labelled results: a :class:`~tetherdyn.integrate.Solution` as an ``xarray.Dataset``.

:func:`to_dataset` gives every quantity both nondimensionally (the paper's variables)
and in SI units, with ``units`` and ``long_name`` attributes, and keeps every input
(system, deployment, integrator options, why the run stopped) as dataset attributes.
The datasets of tetherdyn follow the xarray/CF conventions (:func:`cf_attrs`,
:func:`time_coords`): the ``time`` dimension is indexed by time in seconds (so
``ds.sel(time=600.0, method="nearest")`` and ``ds.tip_deflection_m.plot()`` work in
seconds), the nondimensional time is the non-index coordinate ``tbar``, every variable
and coordinate has ``units`` and ``long_name``, and the global attributes carry
``Conventions = "CF-1.10"``, ``history``, the tetherdyn version and, when known, the
scenario's text.
:func:`write_netcdf` and :func:`write_csv` write atomically: to a temporary file in the
destination folder, renamed into place only when complete, so an interrupted run never
leaves a partial file. :func:`atomic_path` is the one helper for that; every writer in
the package uses it. It also refuses unsafe targets (:func:`check_target`: devices,
FIFOs, symbolic links, inputs of the run, a path written twice, an existing file unless
:func:`write_policy` allows replacing it) and defers SIGINT/SIGTERM/SIGHUP until the
temporary file is renamed or removed (:func:`deferred_signals`).
"""

from __future__ import annotations

import contextlib
import csv
import datetime
import math
import os
import signal
import stat
import tempfile
import threading
import warnings
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._version import __version__
from .errors import InputError, TetherdynError, TetherdynWarning
from .system import System

if TYPE_CHECKING:
    import xarray as xr

__all__ = [
    "to_dataset",
    "CONVENTIONS",
    "cf_attrs",
    "time_coords",
    "netcdf_attrs",
    "write_netcdf",
    "write_csv",
    "read_netcdf",
    "atomic_path",
    "check_target",
    "deferred_signals",
    "write_policy",
    "WritePolicy",
    "warn_extension",
    "OutputError",
    "Interrupted",
    "summary",
]


# --------------------------------------------------------------------- attributes
def netcdf_attrs(attrs: Mapping[str, Any], *, prefix: str = "") -> dict[str, Any]:
    """Convert values to types NetCDF attributes accept.

    Numbers and strings pass; booleans become 0/1; ``None`` is dropped; paths become
    strings; sequences of numbers become arrays; nested mappings are flattened as
    ``prefix + key + "." + subkey``; anything else is stored as its ``repr``.
    """
    out: dict[str, Any] = {}
    for key, value in attrs.items():
        name = f"{prefix}{key}"
        if value is None:
            continue
        if isinstance(value, bool | np.bool_):
            out[name] = int(value)
        elif isinstance(value, int | np.integer):
            out[name] = int(value)
        elif isinstance(value, float | np.floating):
            out[name] = float(value)
        elif isinstance(value, str):
            out[name] = value
        elif isinstance(value, os.PathLike):
            out[name] = os.fspath(value)
        elif isinstance(value, Mapping):
            out.update(netcdf_attrs(value, prefix=f"{name}."))
        elif isinstance(value, list | tuple | np.ndarray):
            arr = np.asarray(value)
            if arr.dtype.kind in "biuf" and arr.ndim == 1 and arr.size:
                out[name] = arr.astype(float if arr.dtype.kind == "f" else np.int64)
            elif arr.size == 0:
                continue
            else:
                out[name] = repr(value)
        else:
            out[name] = repr(value)
    return out


def _var(dims, data, units: str, long_name: str) -> xr.Variable:
    import xarray as xr  # noqa: PLC0415 - heavy, loaded when used
    return xr.Variable(dims, np.asarray(data), attrs={"units": units, "long_name": long_name})


CONVENTIONS = "CF-1.10"
"""The metadata conventions the datasets of tetherdyn follow."""


def cf_attrs(title: str, *, created_by: str, scenario_text: str | None = None,
             history: str | None = None) -> dict[str, str]:
    """The global attributes every tetherdyn dataset carries.

    ``title``; ``Conventions`` (:data:`CONVENTIONS`); ``source`` and
    ``tetherdyn_version`` (``tetherdyn.__version__``); ``history``: one line
    ``"<UTC time>: created by tetherdyn <version> (<created_by>)"``, before an earlier
    ``history`` if one is given (CF: newest first); ``scenario_text``, the scenario
    file's text, when given.
    """
    now = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    line = f"{now}: created by tetherdyn {__version__} ({created_by})"
    out = {
        "title": title,
        "Conventions": CONVENTIONS,
        "source": f"tetherdyn {__version__}",
        "tetherdyn_version": __version__,
        "history": line if not history else f"{line}\n{history}",
    }
    if scenario_text is not None:
        out["scenario_text"] = str(scenario_text)
    return out


def time_coords(time_s, tbar=None, *, dim: str = "time",
                long_name: str = "time") -> dict[str, xr.Variable]:
    """Coordinates of a time dimension: ``dim`` itself, the index, in seconds; its copy
    ``<dim>_s`` (the name results have always had); and, if given, the nondimensional
    ``tbar`` (``t c / L0``) as a non-index coordinate."""
    t = np.asarray(time_s, dtype=float)
    out = {dim: _var((dim,), t, "s", long_name),
           f"{dim}_s": _var((dim,), t, "s", long_name)}
    if tbar is not None:
        out["tbar"] = _var((dim,), tbar, "1", "nondimensional time t c / L0")
    return out


# ------------------------------------------------------------------------ dataset
def to_dataset(
    solution,
    *,
    system: System | None = None,
    attrs: Mapping[str, Any] | None = None,
    scenario_text: str | None = None,
) -> xr.Dataset:
    """Label a :class:`~tetherdyn.integrate.Solution` (nondimensional and SI).

    Dimensions: ``time``, ``node`` (the free nodes, the last is the aerostat) and, for
    solutions with ``k > 1`` columns, ``case``. Coordinates: ``time`` (the index, in
    seconds), ``time_s`` (the same seconds), ``tbar`` (nondimensional time), ``zeta``
    (node, ``x / L``); ``height_m(time, node)`` is the nodes' height, which grows with
    ``L(t)``. ``system``, if given, must be the deployment's (a check); ``attrs`` are
    added to the dataset's attributes (e.g. the scenario's values); ``scenario_text``,
    the scenario file's text, is kept as the attribute ``scenario_text``. Global
    attributes follow CF-1.10 (:func:`cf_attrs`).
    """
    import xarray as xr  # noqa: PLC0415 - heavy, loaded when used
    if not hasattr(getattr(solution, "deployment", None), "system"):
        raise InputError(f"to_dataset: needs a Solution of tetherdyn.simulate, got "
                         f"{type(solution).__name__}")
    s = solution.deployment.system
    if system is not None and system != s:
        raise InputError("to_dataset: system differs from the one the solution was computed "
                         "with; its scales would mislabel the results")
    t = np.asarray(solution.t_nondim, dtype=float)
    q = np.asarray(solution.q_nondim, dtype=float)
    v = np.asarray(solution.v_nondim, dtype=float)
    if q.ndim == 2:
        q, v = q[..., None], v[..., None]
    nt, n, k = q.shape
    zeta = np.asarray(solution.disc.mesh.free_nodes, dtype=float)
    if zeta.size != n or t.size != nt:
        raise InputError(f"solution: state shape {q.shape} does not match {t.size} times "
                         f"and {zeta.size} nodes")
    kin = np.asarray(solution.kinetic_nondim, dtype=float).reshape(nt, k)
    pot = np.asarray(solution.potential_nondim, dtype=float).reshape(nt, k)
    ell = np.asarray(solution.length_nondim, dtype=float)
    rate = np.asarray(solution.rate_nondim, dtype=float)
    acc = np.asarray(solution.acceleration_nondim, dtype=float)

    if k == 1:
        field_dims, series_dims = ("time", "node"), ("time",)
        q, v, kin, pot = q[..., 0], v[..., 0], kin[:, 0], pot[:, 0]
    else:
        field_dims, series_dims = ("time", "node", "case"), ("time", "case")
    tip = q[:, -1]
    L = s.length_to_si(ell)
    ds = xr.Dataset(
        data_vars={
            "deflection": _var(field_dims, q, "1", "lateral deflection y / L0"),
            "deflection_m": _var(field_dims, s.length_to_si(q), "m", "lateral deflection"),
            "velocity": _var(field_dims, v, "1", "lateral velocity (d eta / d tbar)"),
            "velocity_m_s": _var(field_dims, s.rate_to_si(v), "m/s", "lateral velocity"),
            "height_m": _var(("time", "node"), L[:, None] * zeta[None, :], "m",
                             "height of the node above the ground roller"),
            "tip_deflection": _var(series_dims, tip, "1", "aerostat deflection y(L) / L0"),
            "tip_deflection_m": _var(series_dims, s.length_to_si(tip), "m",
                                     "aerostat (tip) lateral deflection"),
            "length": _var(("time",), ell, "1", "tether length L / L0"),
            "length_m": _var(("time",), L, "m", "tether length"),
            "rate": _var(("time",), rate, "1", "deployment rate (dL/dt) / c"),
            "rate_m_s": _var(("time",), s.rate_to_si(rate), "m/s", "deployment rate dL/dt"),
            "acceleration": _var(("time",), acc, "1",
                                 "deployment acceleration (d2L/dt2) L0 / c^2"),
            "acceleration_m_s2": _var(("time",), s.acceleration_to_si(acc),
                                      "m/s^2", "deployment acceleration d2L/dt2"),
            "kinetic_energy": _var(series_dims, kin, "1", "kinetic energy / (F L0)"),
            "potential_energy": _var(series_dims, pot, "1", "potential energy / (F L0)"),
            "total_energy": _var(series_dims, kin + pot, "1", "total energy / (F L0)"),
            "kinetic_energy_j": _var(series_dims, s.energy_to_si(kin), "J", "kinetic energy"),
            "potential_energy_j": _var(series_dims, s.energy_to_si(pot), "J",
                                       "potential energy"),
            "total_energy_j": _var(series_dims, s.energy_to_si(kin + pot), "J",
                                   "total energy (kinetic + potential)"),
        },
        coords={
            **time_coords(s.time_to_si(t), t),
            "zeta": _var(("node",), zeta, "1", "position along the tether x / L"),
            "node": _var(("node",), np.arange(1, n + 1), "1",
                         "free node index (the last is the aerostat)"),
        },
    )
    if k > 1:
        ds = ds.assign_coords(case=_var(("case",), np.arange(k), "1", "case (column) index"))
    info: dict[str, Any] = {
        "conventions_note": "variables without suffix are nondimensional (paper variables); "
                            "suffixes _m, _s, _m_s, _m_s2, _j are SI",
        "status": int(solution.status),
        "message": str(solution.message),
        "event": solution.event or "",
        "method": solution.method,
        "nsteps": int(solution.nsteps),
        "nrejected": int(solution.nrejected),
        "elements": int(n),
    }
    if solution.event_time_s is not None:
        info["t_event_s"] = float(solution.event_time_s)
    ds.attrs.update(netcdf_attrs(info))
    ds.attrs.update(netcdf_attrs(s.as_attrs(), prefix="system."))
    ds.attrs.update(netcdf_attrs(solution.deployment.as_attrs()))
    ds.attrs.update(netcdf_attrs(dict(solution.options or {}), prefix="integrator."))
    extra = netcdf_attrs(attrs) if attrs else {}
    ds.attrs = {**cf_attrs("tetherdyn simulation", created_by="tetherdyn.results.to_dataset",
                           scenario_text=scenario_text, history=extra.pop("history", None)),
                **ds.attrs, **extra}
    return ds


# ------------------------------------------------------------------------ writers
class OutputError(TetherdynError, OSError):
    """An output file cannot or must not be written (one line, naming the path given)."""


class Interrupted(KeyboardInterrupt):
    """SIGTERM or SIGHUP received (raised by the command line's handlers)."""

    def __init__(self, signum: int) -> None:
        self.signum = int(signum)
        super().__init__(signal.Signals(self.signum).name)


_SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP")
                 if hasattr(signal, name))


@dataclass
class WritePolicy:
    """What the writers may do: replace existing files (``overwrite``), which files are
    inputs of the run (never written), the files written so far (each once), and how to
    say a warning (``warn``; default: :class:`~tetherdyn.errors.TetherdynWarning`)."""

    overwrite: bool = True
    inputs: frozenset = frozenset()
    written: set = field(default_factory=set)
    warn: Callable[[str], None] | None = None
    track: bool = False
    exit_on_second_signal: bool = False


_POLICY = [WritePolicy()]  # the library's: replace files, no inputs known


@contextlib.contextmanager
def write_policy(*, overwrite: bool = False, inputs: Iterable[str | Path] = (),
                 warn: Callable[[str], None] | None = None,
                 exit_on_second_signal: bool = False) -> Iterator[WritePolicy]:
    """Within the body every writer follows this policy: an existing file is replaced
    only when ``overwrite``; none of ``inputs`` is written; no path is written twice.
    With ``exit_on_second_signal`` a second signal during a write ends the process at
    once (:func:`deferred_signals`). (The command line runs each command inside one.)"""
    inp = set()
    for p in inputs:
        with contextlib.suppress(OSError):
            inp.add(os.path.realpath(p))
    policy = WritePolicy(overwrite=overwrite, inputs=frozenset(inp), warn=warn, track=True,
                         exit_on_second_signal=exit_on_second_signal)
    _POLICY.append(policy)
    try:
        yield policy
    finally:
        _POLICY.remove(policy)


def _warn(message: str) -> None:
    hook = _POLICY[-1].warn
    if hook is not None:
        hook(message)
    else:
        warnings.warn(message, TetherdynWarning, stacklevel=3)


def warn_extension(path: str | Path, what: str, suffixes: Iterable[str]) -> None:
    """Warn (one line) when ``path`` does not end with one of ``suffixes``."""
    sfx = tuple(suffixes)
    if Path(path).suffix.lower() not in sfx:
        _warn(f"{path}: writing {what} to a file whose extension is not {' or '.join(sfx)}")


def check_target(path: str | Path, *, claim: bool = True) -> Path:
    """Refuse to write ``path`` unless it is, or will be, a regular file the current
    :func:`write_policy` allows: not a device, FIFO, folder or socket; not a symbolic
    link (never followed); not an input of the run; not written before in the run; an
    existing file only with ``overwrite``. Raises :class:`OutputError`. With ``claim``
    false (a check before a run) the path is not yet counted as written."""
    dest = Path(path)
    policy = _POLICY[-1]
    try:
        st = os.lstat(dest)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise OutputError(f"cannot write {dest}: {exc.strerror or exc}") from None
    if st is not None:
        if stat.S_ISLNK(st.st_mode):
            try:
                target_regular = stat.S_ISREG(os.stat(dest).st_mode)
            except OSError:
                target_regular = True  # a dangling link: still a link
            if not target_regular:
                raise OutputError(f"cannot write {dest}: not a regular file (a device, FIFO, "
                                  "socket or folder); tetherdyn writes regular files only")
            raise OutputError(f"cannot write {dest}: is a symbolic link; links are not "
                              "followed: remove it or choose another output folder")
        if not stat.S_ISREG(st.st_mode):
            raise OutputError(f"cannot write {dest}: not a regular file (a device, FIFO, "
                              "socket or folder); tetherdyn writes regular files only")
    real = os.path.realpath(dest)
    same_input = real in policy.inputs or (st is not None and any(
        _same_file(st, p) for p in policy.inputs))
    if same_input:
        raise OutputError(f"cannot write {dest}: it is an input of this run; choose "
                          "another output name or folder")
    if policy.track and real in policy.written:
        raise OutputError(f"cannot write {dest}: two outputs of this run would both be "
                          "written to it; give them different names")
    if st is not None and not policy.overwrite:
        raise OutputError(f"{dest} exists; give --overwrite to replace it")
    if policy.track and claim:
        policy.written.add(real)
    return dest


def _same_file(st: os.stat_result, other: str) -> bool:
    try:
        o = os.stat(other)
    except OSError:
        return False
    return (o.st_dev, o.st_ino) == (st.st_dev, st.st_ino)


def _deliver(signum: int, handler) -> None:
    """Act on a deferred signal as its handler would have."""
    if handler is signal.default_int_handler or (handler == signal.SIG_DFL
                                                 and signum == signal.SIGINT):
        raise KeyboardInterrupt
    if callable(handler):
        handler(signum, None)
    elif handler == signal.SIG_DFL:
        signal.raise_signal(signum)


_PENDING: list[Path] = []
"""Temporary files of the writes in progress (removed on a second signal)."""


def _abandon_writes(signum: int, old: dict) -> None:
    """A second signal during a deferred write: remove the temporary files now (the
    earlier files are untouched: nothing was renamed), then end the run. Under the
    command line's policy the process exits at once (``128 + signal``; nothing can
    hang in a library's lock); otherwise the original handlers are restored and the
    signal acted on (``KeyboardInterrupt`` for SIGINT)."""
    for p in list(_PENDING):
        with contextlib.suppress(OSError):
            os.unlink(p)
    name = signal.Signals(signum).name
    if _POLICY[-1].exit_on_second_signal:
        with contextlib.suppress(OSError):
            os.write(2, f"tetherdyn: interrupted ({name} again during a write: the files "
                        "being written were abandoned, earlier files kept)\n".encode())
        os._exit(128 + signum)
    for s, h in old.items():
        signal.signal(s, h)
    _deliver(signum, old.get(signum, signal.SIG_DFL))


@contextlib.contextmanager
def deferred_signals() -> Iterator[list[int]]:
    """Record SIGINT, SIGTERM and SIGHUP during the body instead of acting on them;
    yield the list of those received. On leaving, the handlers are restored and the
    first signal received is acted on (after the caller's cleanup inside the body).

    A ``KeyboardInterrupt`` raised inside netCDF4/HDF5's close can deadlock on the
    library's lock; recording the signal and acting on it afterwards avoids that. A
    second signal (the user insisting: the write hangs, or is too slow) is not deferred:
    the temporary files of the writes in progress are removed and the run ends at once
    (:func:`_abandon_writes`), the earlier files intact.
    Outside the main thread (no signal handlers there) it does nothing."""
    got: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield got
        return
    old = {}

    def record(signum, frame):
        got.append(signum)
        if len(got) > 1:
            _abandon_writes(signum, old)

    for s in _SIGNALS:
        h = signal.getsignal(s)
        if h in (signal.SIG_IGN, None):
            continue
        old[s] = h
        signal.signal(s, record)
    try:
        yield got
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        if len(got) == 1 and got[0] in old:  # a second one was acted on at once
            _deliver(got[0], old[got[0]])


def _named(exc: BaseException, tmp: Path, dest: Path) -> BaseException:
    """``exc`` reworded to name ``dest`` (the path the user gave), never the temp file."""
    if not isinstance(exc, Exception) or isinstance(exc, TetherdynError):
        return exc
    text = str(exc)
    if isinstance(exc, OSError):
        text = exc.strerror or text
    elif str(tmp) not in text and tmp.name not in text:
        return exc  # it does not name the temporary file: unchanged
    text = text.replace(str(tmp), str(dest)).replace(tmp.name, dest.name)
    return OutputError(f"cannot write {dest}: {text}")


@contextlib.contextmanager
def atomic_path(path: str | Path, *, suffix: str = ".tmp") -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it to ``path`` on success.

    ``suffix`` ends the temporary file's name (for writers that choose their format by
    the name, e.g. ``".tmp.gif"``).

    ``path`` is first checked (:func:`check_target`). If the body raises, or a signal
    (SIGINT, SIGTERM, SIGHUP) arrives before the rename, the temporary file is removed
    and ``path`` is untouched; the signal is then acted on (:func:`deferred_signals`).
    Errors name ``path``, never the temporary file.
    """
    dest = check_target(path)
    folder = dest.parent if str(dest.parent) else Path(".")
    with deferred_signals() as got:
        try:
            folder.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=suffix, dir=folder)
        except OSError as exc:
            raise OutputError(f"cannot write {dest}: {exc.strerror or exc}") from None
        os.close(fd)
        tmp_path = Path(tmp)
        _PENDING.append(tmp_path)
        try:
            yield tmp_path
            if got:  # interrupted: keep the earlier file
                tmp_path.unlink()
                return
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp_path, 0o666 & ~umask)
            os.replace(tmp_path, dest)
        except BaseException as exc:
            with contextlib.suppress(OSError):
                tmp_path.unlink()
            new = _named(exc, tmp_path, dest)
            if new is exc:
                raise
            raise new from None
        finally:
            with contextlib.suppress(ValueError):
                _PENDING.remove(tmp_path)


def write_netcdf(ds: xr.Dataset, path: str | Path) -> Path:
    """Write ``ds`` to a NetCDF-4 file atomically; returns the path."""
    dest = Path(path)
    encoding = {name: {"zlib": True, "complevel": 4} for name in ds.data_vars
                if ds[name].dtype.kind == "f"}
    warn_extension(dest, "NetCDF", (".nc", ".nc4", ".cdf", ".netcdf"))
    with atomic_path(dest) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4", encoding=encoding)
    return dest


def read_netcdf(path: str | Path) -> xr.Dataset:
    """Load a dataset written by :func:`write_netcdf` into memory (file closed)."""
    import xarray as xr  # noqa: PLC0415 - heavy, loaded when used
    p = Path(path)
    if not p.is_file():
        raise InputError(f"results {p}: no such file")
    try:
        with xr.open_dataset(p, engine="netcdf4") as ds:
            return ds.load()
    except OSError as exc:
        raise InputError(f"results {p}: cannot be read as NetCDF ({exc.strerror or exc})") from None


def _series_columns(ds: xr.Dataset) -> list[tuple[str, np.ndarray]]:
    """Time-series variables (dims ``time`` or ``time, case``) as named columns."""
    cols: list[tuple[str, np.ndarray]] = [("time_s", ds["time_s"].values),
                                          ("tbar", ds["tbar"].values)]
    for name, var in ds.data_vars.items():
        if var.dims == ("time",):
            cols.append((str(name), var.values))
        elif var.dims == ("time", "case"):
            for j, c in enumerate(ds["case"].values):
                cols.append((f"{name}_case{c}", var.values[:, j]))
    return cols


def write_csv(ds: xr.Dataset, path: str | Path) -> Path:
    """Write the time series of ``ds`` (one row per output time) to CSV atomically.

    Attributes come first as ``# key = value`` comment lines (skipped by
    :func:`tetherdyn.tables.read_columns`); columns for ``case`` datasets are suffixed
    ``_case<i>``. Node-by-node fields are in the NetCDF file only.
    """
    dest = Path(path)
    cols = _series_columns(ds)
    units = {str(k): v.attrs.get("units", "") for k, v in ds.variables.items()}
    warn_extension(dest, "CSV", (".csv", ".txt"))
    with atomic_path(dest) as tmp, tmp.open("w", newline="") as fh:
        for key, value in ds.attrs.items():
            text = np.array2string(value, separator=" ") if isinstance(value, np.ndarray) \
                else str(value)
            fh.write(f"# {key} = {' '.join(text.split())}\n")
        fh.write("# units: " + ", ".join(
            f"{name}=[{units.get(name.split('_case')[0], '')}]" for name, _ in cols) + "\n")
        w = csv.writer(fh)
        w.writerow([name for name, _ in cols])
        data = np.column_stack([c for _, c in cols])
        for row in data:
            w.writerow([repr(float(x)) for x in row])
    return dest


# ------------------------------------------------------------------------ summary
def summary(ds: xr.Dataset, *, wall_time: float | None = None) -> str:
    """A few lines describing a run: final length, largest tip deflection, steps, status."""
    tip = np.abs(ds["tip_deflection_m"].values)
    tip = tip.reshape(tip.shape[0], -1)
    i = int(np.nanargmax(tip.max(axis=1))) if tip.size else 0
    t_end = float(ds["time_s"].values[-1])
    lines = [
        f"deployment:          {ds.attrs.get('deployment', '')}",
        f"simulated:           {t_end:.6g} s, final length {float(ds['length_m'][-1]):.6g} m",
        f"max tip deflection:  {float(tip[i].max()):.6g} m at t = "
        f"{float(ds['time_s'].values[i]):.6g} s (length {float(ds['length_m'][i]):.6g} m)",
        f"steps:               {ds.attrs.get('nsteps', 0)} accepted, "
        f"{ds.attrs.get('nrejected', 0)} rejected ({ds.attrs.get('method', '')}, "
        f"{ds.attrs.get('elements', '?')} elements)",
    ]
    if wall_time is not None:
        lines.append(f"wall time:           {wall_time:.3g} s")
    status = {0: "ok", 1: "stopped by event"}.get(int(ds.attrs.get("status", -1)), "failed")
    msg = ds.attrs.get("message", "")
    lines.append(f"status:              {status}: {msg}")
    if ds.attrs.get("inclination_warning"):
        lines.append(str(ds.attrs["inclination_warning"]))
    if not math.isfinite(float(tip[i].max())):
        lines.append("warning:             non-finite deflection in the results")
    return "\n".join(lines)
