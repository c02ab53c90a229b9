"""The figure of a case study re-run with the nonlinear model, beside the linear run
(plotting layer; the data: :class:`tetherdyn.casestudy.NonlinearCaseStudy`)."""

from __future__ import annotations

from .casestudy import NonlinearCaseStudy
from .plots import new_figure

__all__ = ["comparison_figure"]


def comparison_figure(ncs: NonlinearCaseStudy, *, title: str | None = None):
    """The linear and nonlinear runs of a case study side by side (four panels):
    aerostat path (altitude against blow-by), blow-by and winch tension against time,
    altitude against time with the tether length; the linear model's ``t*`` and the
    first limit of the deflected state marked."""
    ds = ncs.to_dataset()
    t = ds["time"].values
    fig, axes = new_figure(nrows=2, ncols=2, width=9.0, height=6.4)
    (a_path, a_blow), (a_ten, a_alt) = axes
    has_lin = "linear_altitude_m" in ds
    nl_label = f"nonlinear ({ncs.description.split(',')[0]})"
    a_path.plot(ds["nonlinear_blow_by_m"] / 1e3, ds["nonlinear_altitude_m"] / 1e3, "C1",
                label=nl_label)
    a_blow.plot(t, ds["nonlinear_blow_by_m"] / 1e3, "C1", label=nl_label)
    a_ten.plot(t, ds["nonlinear_winch_tension_n"] / 1e3, "C1", label=nl_label + ": winch")
    a_ten.plot(t, ds["nonlinear_max_tension_n"] / 1e3, "C1", ls=":", lw=0.8,
               label="nonlinear: largest tension")
    a_alt.plot(t, ds["nonlinear_altitude_m"] / 1e3, "C1", label=nl_label)
    a_alt.plot(t, ds["length_m"] / 1e3, "0.5", ls="--", lw=0.8, label="tether length L(t)")
    if has_lin:
        a_path.plot(ds["linear_blow_by_m"] / 1e3, ds["linear_altitude_m"] / 1e3, "C0",
                    label="linear (paper)")
        a_blow.plot(t, ds["linear_blow_by_m"] / 1e3, "C0", label="linear (paper)")
        a_ten.plot(t, ds["linear_winch_tension_n"] / 1e3, "C0",
                   label="linear: base tension P(0, t)")
        a_alt.plot(t, ds["linear_altitude_m"] / 1e3, "C0", label="linear (paper)")
    wl = ncs.working_load_n
    if wl is not None:
        a_ten.axhline(wl / 1e3, color="C3", lw=0.7, ls="-.", label="working load")
    marks = []
    vd = ncs.limits
    if vd.found:
        marks.append((vd.time_s, "C1", f"nonlinear: {vd.limit.replace('_', ' ')}"))
    if has_lin and ncs.linear is not None:
        c = ncs.linear.critical if ncs.linear.critical.found else ncs.linear.continuum
        if c.found:
            marks.append((c.time_s, "C0", f"linear: {c.kind} t*"))
    for tm, colour, label in marks:
        for a in (a_blow, a_ten, a_alt):
            a.axvline(tm, color=colour, lw=0.8, ls="--")
        a_alt.text(tm, 0.02, " " + label, color=colour, rotation=90, fontsize=6,
                   transform=a_alt.get_xaxis_transform(), va="bottom")
    a_path.set(xlabel="blow-by / lateral offset [km]", ylabel="altitude [km]",
               title="aerostat path")
    a_blow.set(xlabel="time [s]", ylabel="blow-by [km]", title="blow-by")
    a_ten.set(xlabel="time [s]", ylabel="tension [kN]", title="winch tension")
    a_alt.set(xlabel="time [s]", ylabel="altitude [km]", title="altitude")
    for a in (a_path, a_blow, a_ten, a_alt):
        a.legend(fontsize=6)
    a_path.set_xlim(left=0.0)
    a_path.set_ylim(bottom=0.0)
    fig.suptitle(title or f"{ncs.name}: linear and nonlinear models in wind", fontsize=10)
    return fig
