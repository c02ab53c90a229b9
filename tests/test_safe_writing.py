"""Safe writing and clean interrupts: every refusal is one line on stderr, exit status
non-zero, no traceback, the earlier file intact and no temporary file left."""

from __future__ import annotations

import errno
import importlib
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
import xarray as xr

from tetherdyn import limits
from tetherdyn.cli import main
from tetherdyn.commands import stability
from tetherdyn.commands._common import _budget_of
from tetherdyn.errors import InputError

ROOT = Path(__file__).resolve().parent.parent

HOLD = """
[system]
preset = "table1"

[deployment]
kind = "hold"
duration_s = 2.0
initial_length_m = 100.0

[mesh]
elements = 4

[initial]
kind = "mode"
tip_amplitude_m = 0.01

[integrator]
output_points = 5
"""


def run(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def one_line_error(code, err) -> str:
    assert code != 0
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err and lines[0].startswith("tetherdyn: error: ")
    return lines[0]


def no_temp_files(folder: Path) -> None:
    assert [p.name for p in folder.rglob("*.tmp")] == []


@pytest.fixture
def scen(tmp_path):
    p = tmp_path / "hold.toml"
    p.write_text(HOLD)
    return p


@pytest.fixture
def earlier(tmp_path, scen, capsys):
    """An output folder holding results.nc of an earlier run."""
    out = tmp_path / "out"
    code, _, err = run(["simulate", scen, "-o", out, "-q"], capsys)
    assert code == 0, err
    return out / "results.nc"


# ------------------------------------------------------------------ safe writing
def test_existing_file_needs_overwrite(scen, earlier, capsys):
    before = earlier.read_bytes()
    code, _, err = run(["simulate", scen, "-o", earlier.parent, "-q"], capsys)
    line = one_line_error(code, err)
    assert str(earlier) in line and "--overwrite" in line
    assert earlier.read_bytes() == before
    code, _, err = run(["simulate", scen, "-o", earlier.parent, "-q", "--overwrite"], capsys)
    assert code == 0, err
    no_temp_files(earlier.parent)


def test_overwrite_is_one_shared_option_said_in_every_help(capsys):
    for cmd in ("simulate", "report", "sweep", "stability", "reproduce", "chart", "demo",
                "case-study", "equilibrium", "envelope", "rom"):
        with pytest.raises(SystemExit):
            main([cmd, "--help"])
        out = capsys.readouterr().out
        assert "--overwrite" in out, cmd
        assert "symbolic links are refused" in " ".join(out.split()), cmd


def test_never_writes_an_input_of_the_run(tmp_path, scen, capsys):
    before = scen.read_bytes()
    code, _, err = run(["simulate", scen, "-o", tmp_path, "-q", "--overwrite",
                        "--csv", "hold.toml"], capsys)
    line = one_line_error(code, err)
    assert str(tmp_path / "hold.toml") in line and "input" in line
    assert scen.read_bytes() == before
    no_temp_files(tmp_path)


def test_never_writes_a_table_the_scenario_reads(tmp_path, capsys):
    table = tmp_path / "deploy.csv"
    table.write_text("time_s,length_m\n0,100\n1,101\n2,102\n")
    s = tmp_path / "t.toml"
    s.write_text(HOLD.replace('kind = "hold"\nduration_s = 2.0\ninitial_length_m = 100.0',
                              'kind = "table"\ntable = "deploy.csv"'))
    before = table.read_bytes()
    code, _, err = run(["simulate", s, "-o", tmp_path, "-q", "--overwrite",
                        "--csv", "deploy.csv"], capsys)
    line = one_line_error(code, err)
    assert "input" in line
    assert table.read_bytes() == before


def test_two_outputs_onto_one_path(tmp_path, scen, capsys):
    code, _, err = run(["simulate", scen, "-o", tmp_path / "o", "-q", "--csv", "results.nc"],
                       capsys)
    line = one_line_error(code, err)
    assert "two outputs" in line
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("target", ["/dev/full", "/dev/stdout", "/dev/null"])
def test_refuses_devices(tmp_path, scen, capsys, target):
    if not os.path.exists(target):
        pytest.skip(f"no {target}")
    code, _, err = run(["simulate", scen, "-o", tmp_path, "-q", "--overwrite",
                        "--csv", target], capsys)
    line = one_line_error(code, err)
    # /dev/stdout is a link: to a terminal or pipe (not regular) or, under capture, a file
    assert target in line and ("not a regular file" in line or "symbolic link" in line)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs")
def test_refuses_a_fifo(tmp_path, scen, capsys):
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    code, _, err = run(["simulate", scen, "-o", tmp_path, "-q", "--overwrite",
                        "--csv", "pipe.csv"], capsys)
    assert "not a regular file" in one_line_error(code, err)


def test_refuses_symbolic_links(tmp_path, scen, capsys):
    out = tmp_path / "out"
    out.mkdir()
    target = tmp_path / "elsewhere.nc"
    target.write_text("keep me")
    (out / "results.nc").symlink_to(target)
    code, _, err = run(["simulate", scen, "-o", out, "-q", "--overwrite"], capsys)
    line = one_line_error(code, err)
    assert "symbolic link" in line and str(out / "results.nc") in line
    assert target.read_text() == "keep me" and (out / "results.nc").is_symlink()


def test_warns_when_extension_does_not_match(tmp_path, scen, capsys):
    code, _, err = run(["simulate", scen, "-o", tmp_path, "-q", "--csv", "series.dat"], capsys)
    assert code == 0, err
    warn = [ln for ln in err.splitlines() if "warning" in ln]
    assert len(warn) == 1 and "series.dat" in warn[0] and ".csv" in warn[0]


def test_full_disk_one_line_no_temp_file(scen, earlier, capsys, monkeypatch):
    before = earlier.read_bytes()

    def full(self, path, *args, **kwargs):
        Path(path).write_bytes(b"half a file")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))

    monkeypatch.setattr(xr.Dataset, "to_netcdf", full)
    code, _, err = run(["simulate", scen, "-o", earlier.parent, "-q", "--overwrite"], capsys)
    line = one_line_error(code, err)
    assert str(earlier) in line and "No space left on device" in line
    assert ".tmp" not in line
    assert earlier.read_bytes() == before
    no_temp_files(earlier.parent)


def test_failing_run_keeps_the_earlier_result(scen, earlier, capsys, monkeypatch):
    before = earlier.read_bytes()

    def boom(self, path, *args, **kwargs):
        Path(path).write_bytes(b"half a file")
        raise RuntimeError(f"NetCDF: HDF error writing {path}")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", boom)
    code, _, err = run(["simulate", scen, "-o", earlier.parent, "-q", "--overwrite"], capsys)
    line = one_line_error(code, err)
    assert str(earlier) in line and ".tmp" not in line
    assert earlier.read_bytes() == before
    no_temp_files(earlier.parent)


# -------------------------------------------------------------------- interrupts
WRITER = textwrap.dedent("""
    import sys
    import numpy as np
    import xarray as xr
    from tetherdyn.commands._common import _terminate_on_signals
    from tetherdyn.results import Interrupted, write_netcdf

    out = sys.argv[1]
    ds = xr.Dataset({"a": (("x", "y"), np.random.default_rng(0).random((1500, 400)))})
    try:
        with _terminate_on_signals():
            write_netcdf(ds, out)
            print("ready", flush=True)
            while True:
                write_netcdf(ds, out)
    except Interrupted as exc:
        print(f"tetherdyn: interrupted ({exc})", file=sys.stderr)
        sys.exit(128 + exc.signum)
    except KeyboardInterrupt:
        print("tetherdyn: interrupted", file=sys.stderr)
        sys.exit(130)
""")


@pytest.mark.parametrize("name", ["SIGINT", "SIGTERM", "SIGHUP"])
def test_signal_during_netcdf_write(tmp_path, name):
    sig = getattr(signal, name, None)
    if sig is None or sys.platform == "win32":
        pytest.skip(f"no {name} here")
    out = tmp_path / "big.nc"
    proc = subprocess.Popen([sys.executable, "-c", WRITER, str(out)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(0.3)  # inside one of the writes that follow
        proc.send_signal(sig)
        code = proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    err = proc.stderr.read()
    assert code != 0 and "Traceback" not in err, err
    assert len(err.strip().splitlines()) == 1 and "interrupted" in err
    assert [p.name for p in tmp_path.iterdir()] == ["big.nc"]  # no temp file
    with xr.open_dataset(out, engine="netcdf4") as ds:  # the earlier file, whole
        assert ds["a"].shape == (1500, 400)


def _descendants(pid: int) -> list[int]:
    found, todo = [], [pid]
    while todo:
        p = todo.pop()
        for task in Path(f"/proc/{p}/task").glob("*"):
            with open(task / "children") as fh:
                kids = [int(x) for x in fh.read().split()]
            found += kids
            todo += kids
    return found


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs /proc")
@pytest.mark.parametrize("name", ["SIGTERM", "SIGINT"])
def test_reproduce_stops_its_workers(tmp_path, name):
    sig = getattr(signal, name)
    exe = Path(sys.executable).parent / "tetherdyn"
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "tetherdyn.cli"]
    proc = subprocess.Popen(cmd + ["reproduce", "--jobs", "2", "-f", "9", "11", "-q",
                                   "-o", str(tmp_path / "figs")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    workers: list[int] = []
    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and proc.poll() is None:
            workers = [p for p in _descendants(proc.pid)
                       if "spawn_main" in Path(f"/proc/{p}/cmdline").read_text(
                           errors="replace").replace("\0", " ")]
            if len(workers) >= 2:
                break
            time.sleep(0.1)
        assert len(workers) >= 2, "the workers did not start"
        time.sleep(1.0)  # let them get to work
        proc.send_signal(sig)
        code = proc.wait(timeout=15)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    err = proc.stderr.read()
    assert code != 0 and "Traceback" not in err, err
    assert "interrupted" in err.strip().splitlines()[-1]
    time.sleep(0.5)
    alive = [p for p in workers if Path(f"/proc/{p}").exists()
             and "Z" not in Path(f"/proc/{p}/stat").read_text().split()[2]]
    assert alive == [], "orphan workers"
    no_temp_files(tmp_path)


SLOW_WRITER = textwrap.dedent("""
    import sys
    import time
    import numpy as np
    import xarray as xr
    from tetherdyn.commands._common import _terminate_on_signals
    from tetherdyn.results import Interrupted, write_netcdf, write_policy

    out, library = sys.argv[1], sys.argv[2] == "library"
    ds = xr.Dataset({"a": (("x",), np.arange(1000.0))})
    write_netcdf(ds, out)                       # the earlier file
    real = xr.Dataset.to_netcdf

    def stuck(self, path, *args, **kwargs):     # a write that never completes
        real(self, path, *args, **kwargs)
        print("writing", flush=True)
        time.sleep(60)

    xr.Dataset.to_netcdf = stuck
    try:
        with _terminate_on_signals(), write_policy(overwrite=True,
                                                   exit_on_second_signal=not library):
            write_netcdf(ds * 2, out)
    except Interrupted as exc:
        print(f"tetherdyn: interrupted ({exc})", file=sys.stderr)
        sys.exit(128 + exc.signum)
    except KeyboardInterrupt:
        print("tetherdyn: interrupted", file=sys.stderr)
        sys.exit(130)
""")


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
@pytest.mark.parametrize("mode", ["cli", "library"])
@pytest.mark.parametrize("first, second", [("SIGINT", "SIGINT"), ("SIGTERM", "SIGINT"),
                                           ("SIGINT", "SIGTERM")])
def test_second_signal_during_a_write_aborts_at_once(tmp_path, mode, first, second):
    """The first signal waits for the write (which here never ends); the second ends the
    run at once with no temporary file and the earlier file intact."""
    out = tmp_path / "kept.nc"
    proc = subprocess.Popen([sys.executable, "-c", SLOW_WRITER, str(out), mode], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "writing"
        proc.send_signal(getattr(signal, first))
        time.sleep(0.5)
        assert proc.poll() is None, "the first signal did not wait for the write"
        sent = time.monotonic()
        proc.send_signal(getattr(signal, second))
        code = proc.wait(timeout=10)
        elapsed = time.monotonic() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    err = proc.stderr.read()
    assert elapsed < 5.0 and code != 0, (code, err)
    if mode == "cli":
        assert code == 128 + getattr(signal, second)
    assert "Traceback" not in err and len(err.strip().splitlines()) <= 1, err
    assert [p.name for p in tmp_path.iterdir()] == ["kept.nc"]  # no temp file
    with xr.open_dataset(out, engine="netcdf4") as ds:  # the earlier file, whole
        assert float(ds["a"][-1]) == 999.0


# ------------------------------------------- every command checks its outputs first
ROM = HOLD.replace("[integrator]", "[rom]\nmodel = \"paper\"\n\n[integrator]")


@pytest.mark.parametrize("command, module, work, name", [
    ("stability", "stability", "stability_analysis", "hold_eigenvalues.csv"),
    ("sweep", "sweep", "sweep_from_scenario", "hold_sweep.png"),
    ("rom", "rom", "comparison_from_scenario", "hold_energy.png"),
    ("equilibrium", "equilibrium", "solve_equilibrium", "hold_equilibrium.nc"),
    ("envelope", "envelope", "operating_envelope", "hold_envelope.png"),
])
def test_existing_output_refused_before_any_computation(tmp_path, capsys, monkeypatch,
                                                         command, module, work, name):
    scen = tmp_path / "hold.toml"
    scen.write_text(ROM)
    out = tmp_path / "out"
    out.mkdir()
    (out / name).write_text("an earlier result")

    def never(*args, **kwargs):
        raise AssertionError(f"{work} ran although {name} exists")

    monkeypatch.setattr(importlib.import_module(f"tetherdyn.commands.{module}"), work, never)
    code, _, err = run([command, scen, "-o", out, "-q"], capsys)
    line = one_line_error(code, "\n".join(ln for ln in err.splitlines()
                                          if ": warning: " not in ln))
    assert str(out / name) in line and "--overwrite" in line
    assert (out / name).read_text() == "an earlier result"
    assert sorted(p.name for p in out.iterdir()) == [name]  # nothing else written


def test_stability_plans_the_figures_of_its_simulation(tmp_path, capsys, monkeypatch):
    scen = tmp_path / "up.toml"
    scen.write_text(HOLD.replace('kind = "hold"\nduration_s = 2.0',
                                 'kind = "constant_rate"\nrate_m_s = 1.0\nduration_s = 2.0'))
    def computing(*args, **kwargs):
        raise InputError("computing")

    monkeypatch.setattr(stability, "stability_analysis", computing)
    out = tmp_path / "o"
    out.mkdir()
    (out / "up_energies.png").write_text("earlier")
    code, _, err = run(["stability", scen, "-o", out, "-q", "--simulate"], capsys)
    assert "up_energies.png exists" in one_line_error(code, err)
    code, _, err = run(["stability", scen, "-o", out, "-q"], capsys)  # no figure planned
    assert one_line_error(code, err) == "tetherdyn: error: computing"


# ----------------------------------------------------------------- the budget options
ALLOCATING = ("simulate", "report", "sweep", "stability", "reproduce", "chart", "demo",
              "case-study", "equilibrium", "envelope", "rom", "plan")


def test_budget_options_in_every_allocating_command(capsys):
    for cmd in ALLOCATING:
        with pytest.raises(SystemExit):
            main([cmd, "--help"])
        out = " ".join(capsys.readouterr().out.split())
        assert "--max-memory SIZE" in out and "--max-work OPS" in out, cmd
        assert "2GB, 500MiB" in out, cmd


@pytest.mark.parametrize("option, value, words", [
    ("--max-memory", "1KB", ["needs about", "KiB", "budget 1000 B", "--max-memory"]),
    ("--max-memory", "1kib", ["needs about", "budget 1 KiB", "--max-memory"]),
    ("--max-work", "10", ["operations", "over the budget 10 (--max-work)", "--max-work"]),
])
def test_run_over_the_budget_refused_with_estimate_and_option(tmp_path, scen, capsys,
                                                              option, value, words):
    code, _, err = run(["simulate", scen, "-o", tmp_path / "o", "-q", option, value], capsys)
    line = one_line_error(code, err)
    for w in words:
        assert w in line, line
    assert not (tmp_path / "o").exists()
    code, _, err = run(["simulate", scen, "-o", tmp_path / "o", "-q", option, "1GB"
                        if option == "--max-memory" else "1e12"], capsys)
    assert code == 0, err


@pytest.mark.parametrize("value", ["lots", "-2GB", "0", "3 parsecs"])
def test_bad_budget_is_one_line(tmp_path, scen, capsys, value):
    code, _, err = run(["simulate", scen, "-o", tmp_path, "-q", f"--max-memory={value}"],
                       capsys)
    assert "--max-memory" in one_line_error(code, err)


def test_budget_reaches_worker_processes(monkeypatch):
    monkeypatch.delenv("TETHERDYN_MAX_MEMORY", raising=False)
    args = type("Args", (), {"max_memory": "3MiB", "max_work": None})()
    with _budget_of(args):
        assert limits.memory_budget() == (3 * 2**20, "--max-memory")
        assert float(os.environ["TETHERDYN_MAX_MEMORY"]) == 3 * 2**20
    assert "TETHERDYN_MAX_MEMORY" not in os.environ
    assert limits.memory_budget()[1] != "--max-memory"


# ----------------------------------------------------- sections the command ignores
@pytest.mark.parametrize("command, extra, unused", [
    ("simulate", '[sweep]\nfrequencies_nondim = [1.0, 2.0]\n', "[sweep]"),
    ("simulate", '[rom]\nmodel = "paper"\n\n[stability]\nmodes = 3\n', "[rom], [stability]"),
    ("stability", '[rom]\nmodel = "paper"\n', "[rom]"),
])
def test_unused_sections_reported_in_one_line(tmp_path, capsys, command, extra, unused):
    scen = tmp_path / "x.toml"
    scen.write_text(HOLD + "\n" + extra)
    code, _, err = run([command, scen, "-o", tmp_path / "o", "-q"], capsys)
    assert code == 0, err
    warn = [ln for ln in err.splitlines() if "not used" in ln]
    assert len(warn) == 1 and warn[0].startswith("tetherdyn: warning: "), err
    assert f"{unused} are not used" in warn[0] or f"{unused} is not used" in warn[0]
    assert f"tetherdyn {command}" in warn[0] and str(scen) in warn[0]


def test_no_warning_when_every_section_is_used(tmp_path, scen, capsys):
    code, _, err = run(["simulate", scen, "-o", tmp_path, "-q"], capsys)
    assert code == 0 and "not used" not in err, err
