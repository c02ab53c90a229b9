"""The HTML report renders in a real (headless) browser with its verdict and figures."""

from __future__ import annotations

import base64
import html.parser
import io
import re
import shutil
import subprocess
from pathlib import Path

import matplotlib
import matplotlib.image as mpimg
import numpy as np
import pytest

from tetherdyn.cli import main
from tetherdyn.exact import divergence_length, fe_divergence_length
from tetherdyn.report import Report, Verdict, build_report, render_html
from tetherdyn.system import table1

CHROMIUM = "/usr/bin/chromium"
SCENARIOS = Path(__file__).resolve().parents[1] / "src" / "tetherdyn" / "scenarios"


@pytest.fixture(scope="session")
def chromium() -> str:
    """Path of Debian's chromium, installed with apt when absent."""
    exe = shutil.which("chromium") or (CHROMIUM if Path(CHROMIUM).exists() else None)
    if exe is None:
        apt = shutil.which("apt-get")
        if apt is None:
            pytest.skip("chromium is not installed and apt-get is not available to install it")
        try:
            subprocess.run([apt, "update", "-qq"], check=True, capture_output=True,
                           timeout=300)
            subprocess.run([apt, "install", "-y", "-qq", "chromium"], check=True,
                           capture_output=True, timeout=600,
                           env={"DEBIAN_FRONTEND": "noninteractive",
                                "PATH": "/usr/sbin:/usr/bin:/sbin:/bin"})
        except (subprocess.CalledProcessError, subprocess.TimeoutExpired, OSError) as exc:
            msg = getattr(exc, "stderr", b"") or b""
            pytest.skip("chromium could not be installed with apt-get: "
                        + (msg.decode(errors="replace").strip().splitlines() or [str(exc)])[-1])
        exe = shutil.which("chromium") or CHROMIUM
    return exe


def _browser(chromium: str, page: Path, tmp: Path, *args: str) -> subprocess.CompletedProcess:
    cmd = [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
           "--no-first-run", "--disable-background-networking", "--disable-component-update",
           "--disable-sync", "--disable-dev-shm-usage", f"--user-data-dir={tmp / 'profile'}",
           "--virtual-time-budget=10000", *args, page.resolve().as_uri()]
    return subprocess.run(cmd, capture_output=True, timeout=120, text=True)


def rendered_dom(chromium: str, page: Path, tmp: Path) -> str:
    """The page's DOM after its load handlers ran."""
    res = _browser(chromium, page, tmp, "--dump-dom")
    assert res.returncode == 0, res.stderr[-2000:]
    return res.stdout


def screenshot(chromium: str, page: Path, tmp: Path) -> Path:
    shot = tmp / "page.png"
    res = _browser(chromium, page, tmp, f"--screenshot={shot}", "--window-size=1200,2400")
    assert res.returncode == 0 and shot.exists(), res.stderr[-2000:]
    return shot


class _Images(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.images: list[dict] = []

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.images.append(dict(attrs))


def images(dom: str) -> list[dict]:
    p = _Images()
    p.feed(dom)
    return p.images


def _png_bytes(width: int, height: int, value: int) -> bytes:
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt  # noqa: PLC0415 - pyplot after backend

    fig = plt.figure(figsize=(width / 100, height / 100), dpi=100)
    fig.add_subplot().plot(np.arange(10) * value)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return buf.getvalue()


def _synthetic_report(stable: bool):
    v = Verdict(stable=stable, critical_time_s=None if stable else 8250.0,
                critical_length_m=None if stable else 9.9e3,
                continuum_critical_time_s=None if stable else 8245.0,
                continuum_critical_length_m=None if stable else 9.89e3,
                safe_ceiling_m=9.9e3, required_net_lift_n=3.6e5, required_buoyancy_n=5.1e5,
                mode="none" if stable else "divergence")
    figs = [("first figure", _png_bytes(300, 200, 1)), ("second figure", _png_bytes(400, 250, 2))]
    return Report(title="synthetic <report>", source="x.toml",
                  inputs=[("buoyancy F_b", "500000", "N")], verdict=v, figures=figs,
                  warnings=["tilt beyond small angles"])


@pytest.mark.parametrize("stable", [True, False])
def test_rendered_page_shows_verdict_and_decodes_every_figure(chromium, tmp_path, stable):
    rep = _synthetic_report(stable)
    page = tmp_path / "report.html"
    page.write_text(render_html(rep))
    dom = rendered_dom(chromium, page, tmp_path)
    word = "STABLE" if stable else "UNSTABLE"
    m = re.search(r'<div id="verdict"[^>]*>(.*?)</div>', dom, re.S)
    assert m and re.search(rf"\b{word}\b", m.group(1))
    if not stable:
        assert "8250.0 s" in m.group(1)
    imgs = images(dom)
    assert len(imgs) == len(rep.figures)
    for im, (_, png) in zip(imgs, rep.figures, strict=True):
        assert im["src"].startswith("data:image/png;base64,")
        assert base64.b64decode(im["src"].split(",", 1)[1]) == png
        assert int(im["data-natural-width"]) > 0           # the browser decoded it
    assert f"{len(imgs)} of {len(imgs)} figures displayed" in dom
    assert "&lt;report&gt;" in dom                          # title escaped, not injected


def test_page_is_self_contained(tmp_path):
    text = render_html(_synthetic_report(False))
    assert not re.search(r'(src|href)="(?!data:)', text)    # nothing fetched


def test_scenario_report_in_browser(chromium, tmp_path):
    """`tetherdyn report` on a divergent ascent: the rendered page says UNSTABLE at the
    finite-element critical time, which lies past the continuum limit (DESIGN 5)."""
    s = table1()
    v = 50.0                                   # m/s: fast, so divergence comes early
    n = 16
    lstar_fe = fe_divergence_length(s, v, n)
    lstar = divergence_length(s, v)
    duration = 1.02 * lstar_fe / v
    scen = tmp_path / "ascent.toml"
    scen.write_text(
        '[system]\npreset = "table1"\n'
        f'[deployment]\nkind = "constant_rate"\nrate_m_s = {v}\nduration_s = {duration}\n'
        f"[mesh]\nelements = {n}\n"
        "[integrator]\noutput_points = 400\n"
        "[events]\nslope_limit_rad = false\n"
    )
    page = tmp_path / "report.html"
    assert main(["report", str(scen), "-o", str(page)]) == 0
    dom = rendered_dom(chromium, page, tmp_path)
    m = re.search(r'<div id="verdict"[^>]*>(.*?)</div>', dom, re.S)
    assert m and "UNSTABLE" in m.group(1)
    t_fe = float(re.search(r"t\* = ([0-9.]+) s", m.group(1)).group(1))
    # FE divergence: when K(t) turns singular, l = l*_FE (closed form), to the 0.1 s print
    assert t_fe == pytest.approx((lstar_fe - 1.0) / v, abs=0.1 + 1e-6 * t_fe)
    assert t_fe > (lstar - 1.0) / v            # the continuum limit comes first
    imgs = images(dom)
    assert len(imgs) >= 2 and all(int(im["data-natural-width"]) > 0 for im in imgs)
    shot = screenshot(chromium, page, tmp_path)
    pix = mpimg.imread(shot)
    assert pix.shape[0] > 500 and np.std(pix[..., :3]) > 0.05   # a page, not a blank


def test_wind_scenario_verdict_and_planning_numbers():
    """Case study I (wind, 1.2 m/s to 5 km) is stable; the page's ceiling and lift are
    the continuum closed forms L* = (F - rhoA v^2) / (rhoA g) and
    F_b = m g + rhoA (g L + v^2) (DESIGN section 5)."""
    rep = build_report(SCENARIOS / "case_study_1.toml", mesh=10, eigen_points=20)
    v = rep.verdict
    s = __import__("tetherdyn").table1()
    rho, g, vel, L = s.tether_mass_per_length, s.gravity, 1.2, 5000.0
    assert v.stable and v.critical_time_s is None and v.mode == "none"
    assert v.safe_ceiling_m == pytest.approx((s.net_lift - rho * vel**2) / (rho * g),
                                             rel=1e-9)
    assert v.required_buoyancy_n == pytest.approx(
        s.aerostat_mass * g + rho * (g * L + vel**2), rel=1e-9)
    assert v.safe_ceiling_fe_m > v.safe_ceiling_m          # FE diverges later (h / 2)
    assert len(rep.figures) == 2
    html_text = render_html(rep)
    assert "STABLE" in html_text and "case_study_1.toml" in html_text
