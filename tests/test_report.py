"""The HTML report renders in a real (headless) browser with its verdict and figures."""

from __future__ import annotations

import base64
import html
import html.parser
import io
import json
import re
import shutil
import subprocess
from dataclasses import replace
from pathlib import Path

import matplotlib
import matplotlib.image as mpimg
import numpy as np
import pytest

from tetherdyn import __version__
from tetherdyn.cli import main
from tetherdyn.exact import divergence_length, fe_divergence_length
from tetherdyn.nlstability import deployment_limits
from tetherdyn.report import Report, Verdict, build_report, render_html
from tetherdyn.scenario import load_scenario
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
    body = re.search(r"<body([^>]*)>", dom).group(1)
    assert f'data-figures-decoded="{len(imgs)}"' in body
    assert f'data-figures-total="{len(imgs)}"' in body
    assert "figures displayed" not in dom                   # no leftover check line
    assert "&lt;report&gt;" in dom                          # title escaped, not injected


def test_page_is_self_contained(tmp_path):
    text = render_html(_synthetic_report(False))
    assert not re.search(r'(src|href)="(?!data:)', text)    # nothing fetched


def test_scenario_report_in_browser(chromium, tmp_path):
    """`tetherdyn report` on a divergent ascent: the rendered page says UNSTABLE at the
    finite-element critical time, which lies past the continuum limit (docs/theory.md section 4)."""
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
    assert main(["report", str(scen), "-o", str(tmp_path)]) == 0
    page = tmp_path / "ascent_report.html"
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
    F_b = m g + rhoA (g L + v^2) (docs/theory.md section 4)."""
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


# --------------------------------------------------------- text and layout checks
_LAYOUT_SCRIPT = """
<script>
window.addEventListener('load', function () {
  var body = document.body.getBoundingClientRect(), out = {};
  out.viewport = window.innerWidth;
  out.scrollWidth = document.documentElement.scrollWidth;
  out.overflowing = [];
  document.querySelectorAll('img, table, pre, div, p, h1, h2, ul').forEach(function (el) {
    var r = el.getBoundingClientRect();
    if (r.right > body.right + 1 || r.left < body.left - 1) {
      out.overflowing.push(el.tagName + '#' + el.id + ' ' + r.left + '..' + r.right);
    }
  });
  var order = ['verdict', 'verdict-table', 'warnings', 'inputs', 'figure-1', 'figure-2'];
  out.tops = order.map(function (id) {
    var el = document.getElementById(id);
    return el ? el.getBoundingClientRect().top : null;
  });
  var v = document.getElementById('verdict');
  out.verdictBackground = getComputedStyle(v).backgroundColor;
  out.verdictText = v.innerText;
  out.imgWidths = Array.prototype.map.call(document.querySelectorAll('img'), function (im) {
    return [im.getBoundingClientRect().width, im.naturalWidth];
  });
  var pre = document.createElement('pre');
  pre.id = 'layout';
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
</script>
"""


def layout(chromium: str, page: Path, tmp: Path, width: int = 1000) -> tuple[dict, str]:
    """Measurements of the rendered page (a copy with a measuring script) and its DOM."""
    probe = tmp / f"probe-{width}.html"
    probe.write_text(page.read_text().replace("</body>", _LAYOUT_SCRIPT + "</body>"))
    res = _browser(chromium, probe, tmp, "--dump-dom", f"--window-size={width},2000")
    assert res.returncode == 0, res.stderr[-2000:]
    m = re.search(r'<pre id="layout">(.*?)</pre>', res.stdout, re.S)
    assert m, "the measuring script did not run"
    return json.loads(html.unescape(m.group(1))), res.stdout


def visible_text(dom: str) -> str:
    """The page's text without scripts, styles and the embedded images."""
    dom = re.sub(r"<(script|style)[^>]*>.*?</\1>", " ", dom, flags=re.S)
    dom = re.sub(r'<pre id="layout">.*?</pre>', " ", dom, flags=re.S)
    return html.unescape(re.sub(r"<[^>]+>", " ", dom))


def test_stable_verdict_with_caveats_is_not_a_plain_stable(chromium, tmp_path):
    """A run that left the small-angle range reads "STABLE (linear model), but outside
    its small-angle range from ..." on an amber panel, not a green STABLE."""
    rep = _synthetic_report(True)
    caveat = ("outside its small-angle range from 6.083 km (t = 5318 s; 89.5 deg): see the "
              "nonlinear statics (tetherdyn case-study x)")
    rep = replace(rep, verdict=replace(rep.verdict, caveats=(caveat,)))
    page = tmp_path / "report.html"
    page.write_text(render_html(rep))
    lay, _ = layout(chromium, page, tmp_path)
    assert lay["verdictText"].startswith("STABLE (linear model) \u2014 but outside its "
                                         "small-angle range from 6.083 km")
    assert lay["verdictBackground"] == "rgb(255, 244, 214)"          # amber, not green
    plain = replace(rep, verdict=replace(rep.verdict, caveats=()))
    page.write_text(render_html(plain))
    lay, _ = layout(chromium, page, tmp_path)
    assert lay["verdictText"] == "STABLE \u2014 No divergence during the deployment."
    assert lay["verdictBackground"] == "rgb(227, 244, 227)"          # green


def test_report_of_a_packaged_scenario_text_and_layout(chromium, tmp_path, monkeypatch):
    """`tetherdyn report case_study_2` (by name, from any folder): the page says the
    verdict with its caveat, the wind and atmosphere, the margin and the action, the date,
    the version and the scenario text, in engineering units; nothing overflows the page
    at a desktop or a narrow width, and the sections come in order."""
    monkeypatch.chdir(tmp_path)
    assert main(["report", "case_study_2", "--mesh", "10", "--eigen-points", "24", "-q"]) == 0
    page = tmp_path / "tetherdyn-out" / "case_study_2" / "case_study_2_report.html"
    lay, dom = layout(chromium, page, tmp_path)
    text = " ".join(visible_text(dom).split())
    assert lay["verdictText"].startswith("UNSTABLE")
    assert "Also: outside its small-angle range from" in lay["verdictText"]
    assert re.search(r"t\* = [0-9]+\.[0-9] s \(tether length [0-9.]+ km\)",
                     lay["verdictText"])
    assert f"tetherdyn {__version__}" in text
    assert re.search(r"analysed 20[0-9]{2}-[0-9]{2}-[0-9]{2}T", text)
    assert "wind ([wind]) representative" in text or "wind ([wind]) wind table" in text
    assert "atmosphere ([atmosphere], nonlinear statics) constant atmosphere" in text
    assert "Margin to the target" in text and " km (short)" in text
    assert "Recommended action" in text and "Stop the ascent below 9500 m" in text
    assert "buoyancy F_b 500 kN" in text and "aerostat mass m 15 t" in text
    shown = text.split(" Scenario # ")[0]          # the analysis, not the file's own text
    assert not re.search(r"[0-9]e[+-][0-9]", shown), re.findall(r"\S*[0-9]e[+-][0-9]\S*",
                                                                shown)
    assert "figures displayed" not in text
    scen = re.search(r'<pre id="scenario-text">(.*?)</pre>', dom, re.S)
    assert scen and html.unescape(scen.group(1)) == (SCENARIOS / "case_study_2.toml").read_text()
    for width in (1000, 480):
        lay, _ = layout(chromium, page, tmp_path, width)
        assert lay["overflowing"] == [], (width, lay["overflowing"])
        assert lay["scrollWidth"] <= lay["viewport"], width          # no sideways scroll
        tops = [t for t in lay["tops"] if t is not None]
        assert tops == sorted(tops) and len(tops) == 6
        assert all(0 < w <= lay["viewport"] for w, _ in lay["imgWidths"])
        assert all(nat > 0 for _, nat in lay["imgWidths"])


def test_nonlinear_scenario_report_names_the_first_limit(tmp_path, capsys):
    """[model] kind = "nonlinear": the verdict is the first limit of the deflected state
    (here the working load, lowered below the winch tension), as `tetherdyn stability`
    finds it; the figures are the run's series and its shapes in 2D and 3D."""
    text = (SCENARIOS / "nonlinear_ascent.toml").read_text()
    path = tmp_path / "low_load.toml"
    path.write_text(text.replace("working_load_n = 456e3", "working_load_n = 300e3"))
    assert main(["report", str(path), "-o", str(tmp_path / "out"), "--quiet"]) == 0
    page = (tmp_path / "out" / "low_load_report.html").read_text()
    sc = load_scenario(path)
    model = sc.build_nonlinear()
    vd = deployment_limits(model, k=sc["stability"]["modes"],
                           samples=sc["model"]["limit_samples"])
    assert vd.limit == "working_load"
    t0 = model.horizon_s[0]
    assert "<strong>UNSTABLE</strong>" in page
    assert html.escape(f"Working load at t* = {vd.time_s - t0:.1f} s") in page
    assert "<th>First limit met</th><td class=\"num\">working load</td>" in page
    assert page.count('<figure id="figure-') == 3
    assert "Tether shapes in 3D" in page
    assert "small-angle range of the linear model" not in page
    # the same scenario with its own working load: nothing met, a plain STABLE
    assert main(["report", "nonlinear_ascent", "-o", str(tmp_path / "ok"), "--quiet"]) == 0
    page = (tmp_path / "ok" / "nonlinear_ascent_report.html").read_text()
    assert "<strong>STABLE</strong>" in page and "No limit met" in page
