"""Scenario schema: validation messages, units, alternatives, paths, builders."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from tetherdyn import scenario as sc
from tetherdyn.errors import ScenarioError
from tetherdyn.model import TipLoad
from tetherdyn.scenario import (
    Field,
    Section,
    load_scenario,
    register_section,
    scenario_from_dict,
    schema_markdown,
)
from tetherdyn.system import table1

BASE = {
    "system": {"preset": "table1"},
    "deployment": {"kind": "constant_rate", "rate_m_s": 1.2, "duration_s": 100.0},
}


def with_(section, **keys):
    d = {k: dict(v) for k, v in BASE.items()}
    d.setdefault(section, {}).update(keys)
    return d


def error(data, **kw) -> str:
    with pytest.raises(ScenarioError) as exc:
        scenario_from_dict(data, **kw)
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


# ----------------------------------------------------------------- validation
def test_unknown_section_suggests_closest():
    msg = error({**BASE, "deploymnt": {}})
    assert "[deploymnt]" in msg and "'deployment'" in msg


def test_unknown_key_suggests_closest():
    msg = error(with_("deployment", rate=1.0))
    assert "'rate'" in msg and "'rate_m_s'" in msg
    msg = error(with_("mesh", element=5))
    assert "'elements'" in msg


def test_wrong_type_names_field_and_unit():
    msg = error(with_("system", radius_m="thirty"))
    assert "system.radius_m" in msg and "[m]" in msg and "number" in msg
    msg = error(with_("mesh", elements=10.5))
    assert "mesh.elements" in msg and "integer" in msg
    # a boolean is not a number
    assert "system.buoyancy_n" in error(with_("system", buoyancy_n=True))


def test_choices_and_positivity():
    msg = error(with_("deployment", kind="constant_rat"))
    assert "constant_rate" in msg
    assert "positive" in error(with_("deployment", duration_s=-5.0))


def test_missing_required():
    assert "missing section [deployment]" in error({"system": {"preset": "table1"}})
    msg = error({"system": {"radius_m": 3.0}, "deployment": BASE["deployment"]})
    assert "tether_mass_per_length_kg_m" in msg
    d = with_("deployment")
    del d["deployment"]["rate_m_s"]
    assert "rate_m_s or rate_nondim" in error(d)
    msg = error({"system": {"preset": "table1"}, "deployment": {"rate_m_s": 1.0}})
    assert "missing kind" in msg and "start_cruise_stop" in msg


def test_both_of_a_pair():
    msg = error(with_("deployment", rate_nondim=1e-3))
    assert "rate_m_s" in msg and "rate_nondim" in msg
    msg = error(with_("deployment", initial_length_m=2.0, initial_length_nondim=2.0))
    assert "only one of" in msg


def test_key_of_another_kind_is_refused():
    msg = error(with_("deployment", ramp_time_s=10.0))
    assert "ramp_time_s" in msg and "start_cruise_stop" in msg


def test_impossible_system():
    msg = error(with_("system", buoyancy_n=1000.0))
    assert "net lift" in msg


def test_unit_in_every_dimensional_key():
    """Every key with an SI unit ends with that unit (m/s^2 -> _m_s2, N -> _n)."""
    for sec in sc.sections():
        for f in sec.fields:
            if f.unit in ("", "1"):
                continue
            suffix = "_" + (f.unit.lower().replace("/", "_").replace(" ", "_")
                            .replace("^", "").replace("*", "_"))
            assert f.name.endswith(suffix), f"{sec.name}.{f.name} [{f.unit}]"


CORE = ("system", "deployment", "mesh", "integrator", "initial", "events", "output")


def test_nondimensional_twins():
    """Nondimensional keys are unit "1"; in the core sections each has an SI twin."""
    for sec in sc.sections():
        names = {f.name for f in sec.fields}
        for f in sec.fields:
            if f.name.endswith("_nondim"):
                assert f.unit == "1", f"{sec.name}.{f.name}"
                stem = f.name[: -len("_nondim")]
                if sec.name in CORE:
                    assert any(n.startswith(stem + "_") and n != f.name for n in names), \
                        f"{sec.name}.{f.name}"


# --------------------------------------------------------------- files and paths
def test_relative_table_path_resolved_against_scenario_folder(tmp_path, monkeypatch):
    sub = tmp_path / "case"
    sub.mkdir()
    (sub / "profile.csv").write_text("time_s,length_m\n0,10\n50,40\n100,100\n")
    (sub / "s.toml").write_text(
        '[system]\npreset = "table1"\n[deployment]\nkind = "table"\ntable = "profile.csv"\n'
    )
    monkeypatch.chdir(tmp_path)  # not the scenario's folder
    s = load_scenario(sub / "s.toml")
    assert s["deployment"]["table"] == (sub / "profile.csv").resolve()
    d = s.build_deployment()
    L, _, _ = d.state_si(np.array([0.0, 50.0, 100.0]))
    assert np.allclose(L, [10.0, 40.0, 100.0], rtol=1e-12)


def test_missing_csv_column(tmp_path):
    (tmp_path / "p.csv").write_text("time_s,len\n0,10\n50,40\n")
    s = scenario_from_dict({"system": {"preset": "table1"},
                            "deployment": {"kind": "table", "table": "p.csv"}},
                           folder=tmp_path)
    with pytest.raises(ScenarioError, match="length_m"):
        s.build_deployment()


def test_toml_syntax_error_names_file_and_line(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('[system]\npreset = "table1"\nradius_m = = 3\n')
    with pytest.raises(ScenarioError) as exc:
        load_scenario(p)
    assert str(p) in str(exc.value) and "line 3" in str(exc.value)


def test_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match="no such file"):
        load_scenario(tmp_path / "nope.toml")


# -------------------------------------------------------------------- builders
def test_nondimensional_deployment_matches_closed_form():
    """vt = 5e-4 for tbar = 1e4 from l = 1 ends at l = 1 + 5 (paper units)."""
    d = scenario_from_dict({
        "system": {"preset": "table1"},
        "deployment": {"kind": "constant_rate", "rate_nondim": 5e-4, "duration_nondim": 1e4},
    }).build_deployment()
    t0, t1 = d.horizon_nondim
    assert math.isclose(t1 - t0, 1e4, rel_tol=1e-12)
    assert math.isclose(float(d.length_nondim(t1)), 6.0, rel_tol=1e-12)
    assert math.isclose(float(d.rate_nondim(t0)), 5e-4, rel_tol=1e-12)


def test_constant_rate_to_target_length():
    d = scenario_from_dict(BASE | {
        "deployment": {"kind": "constant_rate", "rate_m_s": 2.0, "target_length_m": 201.0}
    }).build_deployment()
    assert math.isclose(d.duration_s, 100.0, rel_tol=1e-12)


def test_start_cruise_stop_and_system_override():
    s = scenario_from_dict({
        "system": {"preset": "table1", "buoyancy_n": 600e3},
        "deployment": {"kind": "start_cruise_stop", "rate_m_s": 1.0, "ramp_time_s": 10.0,
                       "target_length_m": 101.0},
    })
    system = s.build_system()
    assert system.buoyancy == 600e3 and system.radius == table1().radius
    d = s.build_deployment(system)
    L, v, a = d.state_si(np.array([0.0, d.duration_s]))
    assert np.allclose(L, [1.0, 101.0]) and np.allclose(v, 0.0, atol=1e-12)
    # ramps of 10 s each cover 5 m each: cruise 90 m at 1 m/s
    assert math.isclose(d.duration_s, 110.0, rel_tol=1e-12)


def test_mesh_builder():
    disc = scenario_from_dict(with_("mesh", elements=8, grading=4.0)).build_discretization()
    h = disc.mesh.h
    assert disc.n == 8 and math.isclose(h[-1] / h[0], 4.0, rel_tol=1e-12)


def test_integrator_options():
    s = scenario_from_dict(with_("integrator", output_interval_s=10.0, t_end_s=55.0))
    d = s.build_deployment()
    o = s.integrator_options(d)
    t_s = o["t_eval_s"]
    assert np.allclose(t_s, [0, 10, 20, 30, 40, 50, 55])
    assert o["slope_limit_rad"] == 0.1 and o["length_floor_m"] is None
    s2 = scenario_from_dict(with_("events", slope_limit_rad=False, length_floor_m=2.0)
                            | {"system": {"preset": "table1", "reference_length_m": 2.0}})
    d2 = s2.build_deployment()
    o2 = s2.integrator_options(d2)
    assert o2["slope_limit_rad"] is None
    assert d2.system.length_to_nondim(o2["length_floor_m"]) == 1.0
    with pytest.raises(ScenarioError, match="outside"):
        s3 = s.updated({"integrator": {"t_end_s": 500.0}})
        s3.integrator_options(d)


def test_updated_revalidates():
    s = scenario_from_dict(BASE)
    assert s.updated({"mesh": {"elements": 7}})["mesh"]["elements"] == 7
    with pytest.raises(ScenarioError, match="elements"):
        s.updated({"mesh": {"element": 7}})
    assert "mesh" not in s and "deployment" in s
    s2 = s.updated({"deployment": {"duration_s": None, "target_length_m": 121.0}})
    assert math.isclose(s2.build_deployment().duration_s, 100.0, rel_tol=1e-12)
    assert s["deployment"]["duration_s"] == 100.0  # the original is unchanged


# ------------------------------------------------------------ registration, docs
def test_register_section(monkeypatch):
    monkeypatch.setattr(sc, "_SECTIONS", dict(sc._SECTIONS))
    extra = register_section(Section(
        "gizmo", "A test section.",
        fields=(Field("speed_m_s", "float", "m/s", 3.0, "A speed."),),
    ))
    assert register_section(extra) is extra  # idempotent
    with pytest.raises(ValueError):
        register_section(Section("gizmo", "Another.", fields=()))
    s = scenario_from_dict(BASE | {"gizmo": {"speed_m_s": 4}})
    assert s["gizmo"]["speed_m_s"] == 4.0
    assert scenario_from_dict(BASE)["gizmo"]["speed_m_s"] == 3.0
    assert "'speed_m_s'" in error(BASE | {"gizmo": {"sped_m_s": 4}})
    assert "`speed_m_s`" in schema_markdown()


def test_schema_markdown_lists_every_key():
    md = schema_markdown()
    for sec in sc.sections():
        assert f"## [{sec.name}]" in md
        for f in sec.fields:
            assert f"`{f.name}`" in md


def test_chosen_alternative_clears_the_default():
    s = scenario_from_dict(with_("integrator", output_interval_s=2.0))
    assert s["integrator"]["output_points"] is None
    assert scenario_from_dict(BASE)["integrator"]["output_points"] == 1001


def test_as_attrs_netcdf_safe():
    attrs = scenario_from_dict(with_("events", length_floor_m=False)).as_attrs()
    assert attrs["deployment.rate_m_s"] == 1.2
    assert attrs["events.length_floor_m"] == "false"
    assert "deployment.ramp_time_s" not in attrs  # absent keys are left out
    assert all(isinstance(v, str | int | float | np.ndarray) for v in attrs.values())


@pytest.mark.parametrize("call", [
    lambda: load_scenario("x.toml", strict=True),
    lambda: scenario_from_dict(BASE, base="."),
    lambda: schema_markdown(width=80),
    lambda: sc.run_scenario(scenario_from_dict(BASE), progress=True),
    lambda: register_section(Section("x", "", fields=()), force=True),
    lambda: scenario_from_dict(BASE).build_deployment(system=None, kind="hold"),
    lambda: scenario_from_dict(BASE).build_discretization(elements=3),
    lambda: scenario_from_dict(BASE).updated({}, strict=True),
])
def test_public_functions_reject_unknown_keywords(call):
    with pytest.raises(TypeError):
        call()


def test_initial_state_from_file(tmp_path):
    """A linear profile y = 0.2 zeta [m] is reproduced exactly at the nodes."""
    (tmp_path / "shape.csv").write_text("zeta,deflection_m\n0,0\n0.5,0.1\n1,0.2\n")
    s = scenario_from_dict(BASE | {"system": {"preset": "table1", "reference_length_m": 4.0},
                                   "mesh": {"elements": 5},
                                   "initial": {"kind": "file", "file": "shape.csv"}},
                           folder=tmp_path)
    tether = s.build()
    q0, v0 = s.build_initial_state(tether)
    assert np.allclose(q0, 0.2 * tether.disc.mesh.free_nodes, rtol=1e-14)
    assert np.all(v0 == 0)


def test_section_tip_load_hook_holds_static_equilibrium(monkeypatch):
    """A section's tip load reaches the integrator: a held tether started in the static
    shape of the same steady tip force stays there."""
    monkeypatch.setattr(sc, "_SECTIONS", dict(sc._SECTIONS))
    force_n = 2000.0

    def push(scenario, deployment):
        f = scenario["push"]["force_n"]
        return TipLoad(force_n=lambda t_s: f)

    register_section(Section("push", "Steady lateral tip force.",
                             fields=(Field("force_n", "float", "N", 0.0, "Force."),),
                             tip_load=push))
    s = scenario_from_dict({
        "system": {"preset": "table1"},
        "deployment": {"kind": "hold", "duration_s": 20.0, "initial_length_m": 200.0},
        "mesh": {"elements": 6},
        "initial": {"kind": "static", "tip_force_n": force_n},
        "integrator": {"output_points": 11},
        "push": {"force_n": force_n},
    })
    sol = sc.run_scenario(s)
    tip = sol.tip_deflection_m[:, 0]
    assert tip[0] > 0
    assert np.max(np.abs(tip - tip[0])) < 1e-8 * tip[0]
    # without the section the tether swings back through zero
    free = sc.run_scenario(scenario_from_dict({k: v for k, v in s.raw.items() if k != "push"}))
    assert np.min(free.tip_deflection_m[:, 0]) < 0
    register_section(Section("pull", "Another tip load.", fields=(), tip_load=push))
    with pytest.raises(ScenarioError, match="tip load"):
        sc.run_scenario(scenario_from_dict(dict(s.raw) | {"pull": {}}))


def test_section_run_by_elsewhere_is_refused_not_ignored(monkeypatch):
    """A section that names the function running it (``run_by``) stops run_scenario
    with that name instead of being silently left out of the run."""
    monkeypatch.setattr(sc, "_SECTIONS", dict(sc._SECTIONS))

    def run_gadget(scenario, *, callback=None):
        raise AssertionError("run_scenario must not call the section's runner")

    register_section(Section("gadget", "Needs its own runner.", fields=(), run_by=run_gadget))
    s = scenario_from_dict({
        "system": {"preset": "table1"},
        "deployment": {"kind": "hold", "duration_s": 1.0},
        "gadget": {},
    })
    with pytest.raises(ScenarioError, match=r"\[gadget\] is applied by .*\.run_gadget"):
        sc.run_scenario(s)


@pytest.mark.parametrize("method, lumped", [(None, None), (None, True), (None, False),
                                            ("central", None), ("central", True),
                                            ("newmark", None)])
def test_lumped_mass_is_the_one_the_run_uses(method, lumped):
    """Scenario.lumped_mass (what analyses of the scenario use) is the mass lumping the
    integrator actually applied, as recorded in the Solution's options."""
    raw = {"system": {"preset": "table1"},
           "deployment": {"kind": "hold", "duration_s": 0.5, "initial_length_m": 50.0},
           "mesh": {"elements": 4}, "integrator": {"output_points": 3}}
    if method is not None:
        raw["integrator"]["method"] = method
    if lumped is not None:
        raw["mesh"]["lumped_mass"] = lumped
    s = scenario_from_dict(raw)
    assert sc.run_scenario(s).options["lumped_mass"] is s.lumped_mass


PACKAGED = sorted((Path(sc.__file__).parent / "scenarios").glob("*.toml"))


@pytest.mark.parametrize("path", PACKAGED, ids=[p.name for p in PACKAGED])
def test_packaged_scenarios_validate_and_build(path):
    s = load_scenario(path)
    d = s.build_deployment()
    assert d.duration_s > 0 and s.build_discretization().n >= 1
    assert s.integrator_options(d)["t_eval_s"].size >= 2


def test_example_table_scenario_starts_in_static_equilibrium():
    """The packaged winch example: released from the static shape of a 500 N tip force;
    the tip starts at rest at the deflection of that shape."""
    s = load_scenario(Path(sc.__file__).parent / "scenarios" / "example_winch_table.toml")
    s = s.updated({"integrator": {"t_end_s": 2.0, "output_interval_s": None,
                                  "output_points": 3}, "mesh": {"elements": 8}})
    sol = sc.run_scenario(s)
    dep = sol.deployment
    q0, _ = s.build_initial_state(sol.tether)
    assert np.allclose(sol.deflection_m[0, :, 0], q0) and np.all(sol.velocity_m_s[0] == 0)
    # (P y')' = 0, P y'(L) = f with the effective tension (spline start: rate v, accel. a)
    # P(x) = F - m a - rhoA v^2 - rhoA (g + a) (L - x):  y(L) = f/B ln(P(L)/P(0)),
    # B = rhoA (g + a); linear elements with exact stiffness integrals are nodally exact.
    # Neglected: the transport term rhoA a y_x, relative size rhoA |a| L / F ~ 5e-6.
    sy, f = dep.system, 500.0
    L, v, a = (float(x) for x in dep.state_si(0.0))
    rho = sy.tether_mass_per_length
    B = rho * (sy.gravity + a)
    top = sy.net_lift - sy.aerostat_mass * a - rho * v**2
    exact = f / B * math.log(top / (top - B * L))
    assert math.isclose(q0[-1], exact, rel_tol=2e-5)
