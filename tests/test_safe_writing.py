"""Safe writing and clean interrupts: every refusal is one line on stderr, exit status
non-zero, no traceback, the earlier file intact and no temporary file left."""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
import xarray as xr

from tetherdyn.cli import main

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
