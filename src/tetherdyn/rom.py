"""One-mode reduced-order model and its WKB asymptotics (paper section III).

One-mode model (paper eq. 14)
-----------------------------
The deflection is approximated by one assumed mode, ``eta(z, t) = W(z) q(t)`` with
``W = sin(pi z / 2)`` (paper eq. 13, ``W(0) = 0``, ``W(1) = 1``, so ``q`` is the
aerostat's deflection). Putting ``W`` for both the test and the trial function into
the finite-element weak form (DESIGN section 3; the integrands :data:`tetherdyn.fem.FORMS`)
gives the projected mass, damping and stiffness::

    m1 = l P_mass + mt W(1)^2
    g1 = 2 ldot P_transport
    k1 = lddot P_transport - (ldot^2 / l) P_centrifugal
         + ((1 - mt lddot) / l) P_stiffness - (1/Ft + lddot) P_weight

with ``P_form = int_0^1 form(z, W, W', W, W') dz`` (:func:`projection`). The paper
writes the equation divided by ``P_mass = 1/2`` (i.e. multiplied by 2), so that the
coefficient of ``l q''`` is one::

    (mass_length l + mass_tip mt) q'' + damping ldot q'
        + { chi lddot + kappa lddot / l + delta ldot^2 / l^2
            + alpha / l + beta ldot^2 / l + gamma } q = 0

and the projection gives, with ``s = 1 / P_mass``::

    mass_length = 1                 mass_tip = s W(1)^2 = 2       damping = 2 s P_transport = 1
    alpha = s P_stiffness           beta  = -s P_centrifugal      gamma = -s P_weight / Ft
    chi   = s (P_transport - P_weight)     kappa = -s mt P_stiffness      delta = 0

that is ``alpha = pi^2/4``, ``beta = -(1/2 + pi^2/12)``, ``gamma = -(pi^2/8 + 1/2)/Ft``
and ``kappa = -pi^2 mt / 4`` as printed (eq. 15), but ``chi = -pi^2/8`` (the paper
prints ``1/2 - pi^2/8``, as if the ``(1 - z)`` of the ``lddot eta_z`` term were
dropped) and ``delta = 0`` (the paper has ``4 kappa ldot^2 / l^2``). Both sets are
available (:func:`coefficients`, ``model="galerkin"`` or ``"paper"``); the default is
the consistent Galerkin set. Because the Galerkin set is computed by quadrature of the
same integrands as the finite elements, it cannot drift from :mod:`tetherdyn.fem`.

Physical quantities of the one-mode state are those of the projection (not of the
normalised equation): mass ``m1 = mass / s``, stiffness ``k1 = stiffness / s``, energy
``1/2 m1 q'^2 + 1/2 k1 q^2`` (paper eq. 25 evaluated on ``eta = W q``).

WKB, leading order (paper eqs. 18-24)
-------------------------------------
For slow deployments (``ldot / (l psi) << 1``)::

    psi    = sqrt((alpha / l + gamma) / (mass_length l + mass_tip mt))   instantaneous frequency
    phase  = int_t0^t psi dt,  psibar = phase / (t - t0)   (the paper's mean frequency)
    A0     = a0 / ((alpha / l + gamma)(mass_length l + mass_tip mt))^(1/4)
    E      = (alpha / l + gamma) A0^2 / (2 s)   (= (alpha/l + gamma) A0^2 / 4, eq. 24)
    q      ~ A0 cos(phase)

``E / psi`` is constant: the adiabatic invariant (action) of the mode. So the energy
of a lengthening tether falls and that of a shortening one grows like ``l^(-1/2)`` as
``l -> 0``. Valid for any deployment profile (the phase is integrated by quadrature).

Everything here is nondimensional (DESIGN section 2): times ``tbar``, frequencies per
unit ``tbar``, deflections ``/L0``, energies ``/(F L0)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from . import fem
from .deployment import Deployment
from .errors import InputError, IntegrationError

__all__ = [
    "MODELS",
    "mode_shape",
    "mode_slope",
    "projection",
    "Coefficients",
    "coefficients",
    "OneModeSolution",
    "one_mode_response",
    "WKB",
    "wkb",
]

MODELS = ("galerkin", "paper")

_QUAD_X, _QUAD_W = np.polynomial.legendre.leggauss(32)   # smooth integrands: ~1e-16


def mode_shape(z) -> np.ndarray:
    """Assumed mode ``W(z) = sin(pi z / 2)`` (paper eq. 13), ``z`` in ``[0, 1]``."""
    return np.sin(0.5 * np.pi * np.asarray(z, dtype=float))


def mode_slope(z) -> np.ndarray:
    """``W'(z) = (pi / 2) cos(pi z / 2)``."""
    return 0.5 * np.pi * np.cos(0.5 * np.pi * np.asarray(z, dtype=float))


def projection(form: fem.Form) -> float:
    """``int_0^1 form(z, W, W', W, W') dz`` by 32-point Gauss-Legendre quadrature.

    ``form`` is one of the finite-element weak forms (:data:`tetherdyn.fem.FORMS`)
    with the assumed mode as both test and trial function. The integrands are
    trigonometric polynomials times polynomials of low degree, so the quadrature is
    exact to rounding.
    """
    z = 0.5 * (_QUAD_X + 1.0)
    W, dW = mode_shape(z), mode_slope(z)
    return float(0.5 * np.dot(_QUAD_W, form(z, W, dW, W, dW)))


@dataclass(frozen=True)
class Coefficients:
    """Coefficients of the one-mode equation (paper eq. 14) in the paper's normalisation.

    ``mass(l) q'' + damping(ldot) q' + stiffness(l, ldot, lddot) q = 0`` with

    * ``mass = mass_length l + mass_tip mt``
    * ``damping = damping_coefficient ldot``
    * ``stiffness = chi lddot + kappa lddot/l + delta ldot^2/l^2 + alpha/l
      + beta ldot^2/l + gamma``

    ``scale`` is the factor the projected equation was multiplied by (``1 / int W^2``
    = 2): physical modal mass and stiffness are ``mass / scale`` and
    ``stiffness / scale``. ``mt`` and ``Ft`` are the nondimensional aerostat mass and
    net lift the coefficients were made for.
    """

    model: str
    alpha: float
    beta: float
    gamma: float
    chi: float
    kappa: float
    delta: float
    mass_length: float
    mass_tip: float
    damping_coefficient: float
    scale: float
    mt: float
    Ft: float

    def mass(self, l) -> np.ndarray:  # noqa: E741
        """``mass_length l + mass_tip mt`` (the paper's ``2 mt + l``)."""
        return self.mass_length * np.asarray(l, dtype=float) + self.mass_tip * self.mt

    def damping(self, ldot) -> np.ndarray:
        """``damping_coefficient ldot`` (the paper's ``ldot``)."""
        return self.damping_coefficient * np.asarray(ldot, dtype=float)

    def static_stiffness(self, l) -> np.ndarray:  # noqa: E741
        """``alpha / l + gamma``: the stiffness without the deployment terms."""
        return self.alpha / np.asarray(l, dtype=float) + self.gamma

    def stiffness(self, l, ldot, lddot) -> np.ndarray:  # noqa: E741
        """Full stiffness coefficient of ``q`` in eq. 14."""
        l = np.asarray(l, dtype=float)  # noqa: E741
        ldot = np.asarray(ldot, dtype=float)
        lddot = np.asarray(lddot, dtype=float)
        return (self.chi * lddot + self.kappa * lddot / l + self.delta * ldot**2 / l**2
                + self.alpha / l + self.beta * ldot**2 / l + self.gamma)

    def frequency(self, l) -> np.ndarray:  # noqa: E741
        """WKB frequency ``psi = sqrt((alpha/l + gamma) / mass(l))`` (nondimensional)."""
        k = self.static_stiffness(l)
        if np.any(k <= 0):
            l_arr = np.broadcast_to(np.asarray(l, dtype=float), np.shape(k))
            raise InputError(
                "one-mode model: the mode's static stiffness alpha/l + gamma is not "
                f"positive at l = {float(l_arr[np.argmax(k <= 0)]):.6g} (tether at or "
                "beyond its zero-base-tension length); the frequency is undefined"
            )
        return np.sqrt(k / self.mass(l))


def coefficients(Ft: float, mt: float, *, model: str = "galerkin") -> Coefficients:
    """Coefficients of eq. 14 for nondimensional net lift ``Ft`` and aerostat mass ``mt``.

    ``model="galerkin"`` projects the finite-element weak forms onto
    ``W = sin(pi z / 2)`` (see the module docstring for the mapping);
    ``model="paper"`` returns eq. 15 as printed, with the paper's
    ``kappa (lddot/l + 4 ldot^2/l^2)`` (``delta = 4 kappa``).
    """
    if model not in MODELS:
        raise InputError(f"one-mode model: unknown coefficient set {model!r}; "
                         f"choose from {MODELS}")
    if not (np.isfinite(Ft) and Ft > 0 and np.isfinite(mt) and mt >= 0):
        raise InputError("one-mode model: Ft must be positive and mt non-negative")
    Ft, mt = float(Ft), float(mt)
    pi2 = np.pi**2
    if model == "paper":
        kappa = -pi2 / 4.0 * mt
        return Coefficients(
            model="paper", alpha=pi2 / 4.0, beta=-(0.5 + pi2 / 12.0),
            gamma=-(pi2 / 8.0 + 0.5) / Ft, chi=0.5 - pi2 / 8.0, kappa=kappa,
            delta=4.0 * kappa, mass_length=1.0, mass_tip=2.0, damping_coefficient=1.0,
            scale=2.0, mt=mt, Ft=Ft,
        )
    P = {name: projection(form) for name, form in fem.FORMS.items()}
    tip = float(mode_shape(1.0)) ** 2
    s = 1.0 / P["mass"]
    return Coefficients(
        model="galerkin",
        alpha=s * P["stiffness"],
        beta=-s * P["centrifugal"],
        gamma=-s * P["weight"] / Ft,
        chi=s * (P["transport"] - P["weight"]),
        kappa=-s * mt * P["stiffness"],
        delta=0.0,
        mass_length=1.0,
        mass_tip=s * tip,
        damping_coefficient=2.0 * s * P["transport"],
        scale=s,
        mt=mt,
        Ft=Ft,
    )


# ------------------------------------------------------------------ time integration
@dataclass(frozen=True, eq=False)
class OneModeSolution:
    """Numerical solution of the one-mode equation (nondimensional).

    ``t`` (nt,), ``q`` modal (= aerostat) deflection, ``v = q'``, ``length``, ``rate``,
    ``acceleration`` (nt,), ``energy`` = ``1/2 m1 v^2 + 1/2 k1 q^2`` with the physical
    modal mass and full stiffness (paper eq. 25 on ``eta = W q``).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    length: np.ndarray
    rate: np.ndarray
    acceleration: np.ndarray
    energy: np.ndarray
    coefficients: Coefficients
    nfev: int


def one_mode_response(
    deployment: Deployment,
    q0: float,
    v0: float = 0.0,
    *,
    model: str = "galerkin",
    t_span: tuple[float, float] | None = None,
    t_eval=None,
    rtol: float = 1e-10,
    atol: float | None = None,
) -> OneModeSolution:
    """Integrate the one-mode equation (eq. 14) from ``q(t0) = q0``, ``q'(t0) = v0``.

    Any deployment profile; ``t_span`` defaults to its horizon, ``t_eval`` (output
    times, nondimensional) to 4001 equally spaced instants. Eighth-order Runge-Kutta
    (DOP853) with relative tolerance ``rtol`` and absolute tolerance ``atol``
    (default ``1e-12`` times the initial amplitude).
    """
    coef = coefficients(deployment.system.Ft, deployment.system.mt, model=model)
    t0, t1 = t_span if t_span is not None else deployment.horizon
    deployment.check_times([t0, t1])
    if not t1 > t0:
        raise InputError("one-mode model: t_span must be increasing")
    t_out = np.linspace(t0, t1, 4001) if t_eval is None else deployment.check_times(t_eval)
    tol = 1e-12 * max(1.0, abs(t1))
    if (t_out.ndim != 1 or t_out.size == 0 or np.any(np.diff(t_out) <= 0)
            or t_out[0] < t0 - tol or t_out[-1] > t1 + tol):
        raise InputError("one-mode model: t_eval must increase within t_span")
    t_out = np.clip(t_out, t0, t1)
    q0 = float(q0)
    v0 = float(v0)
    if atol is None:
        atol = 1e-12 * max(abs(q0), abs(v0), 1e-300)

    def rhs(t, y):
        ell, ld, ldd = deployment.state(t)
        return [y[1], -(coef.damping(ld) * y[1] + coef.stiffness(ell, ld, ldd) * y[0])
                / coef.mass(ell)]

    # never step across a breakpoint of the profile (lddot may jump there)
    bps = deployment.ppoly.x
    bps = np.unique(np.concatenate([[t0, t1], bps[(bps > t0) & (bps < t1)]]))
    ys, nfev = [], 0
    y = np.array([q0, v0])
    for k, (a, b) in enumerate(zip(bps[:-1], bps[1:], strict=True)):
        last = k == bps.size - 2
        sel = t_out[(t_out >= a) & ((t_out < b) | last)]
        r = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=rtol, atol=atol,
                      dense_output=True)
        if r.status < 0:
            raise IntegrationError(f"one-mode model: {r.message}")
        nfev += r.nfev
        ys.append(r.sol(sel).reshape(2, -1))
        y = r.y[:, -1]
    t = t_out
    Y = np.concatenate(ys, axis=1)
    ell, ld, ldd = deployment.state(t)
    q, v = Y[0], Y[1]
    energy = 0.5 * (coef.mass(ell) * v**2 + coef.stiffness(ell, ld, ldd) * q**2) / coef.scale
    return OneModeSolution(t=t, q=q, v=v, length=ell, rate=ld, acceleration=ldd,
                           energy=energy, coefficients=coef, nfev=nfev)


# ------------------------------------------------------------------------------ WKB
@dataclass(frozen=True, eq=False)
class WKB:
    """Leading-order WKB solution of the one-mode model at times ``t`` (nondimensional).

    ``frequency`` psi, ``phase`` ``int_t0^t psi``, ``mean_frequency`` psibar
    (``phase / (t - t0)``, ``psi(t0)`` at ``t0``), ``envelope`` A0, ``energy``
    (eq. 24), ``deflection`` ``A0 cos(phase)``, ``length`` l; ``t0`` the reference
    instant where ``A0 = amplitude``.
    """

    t: np.ndarray
    t0: float
    length: np.ndarray
    frequency: np.ndarray
    phase: np.ndarray
    mean_frequency: np.ndarray
    envelope: np.ndarray
    energy: np.ndarray
    deflection: np.ndarray
    coefficients: Coefficients


def wkb(
    deployment: Deployment,
    t,
    *,
    amplitude: float,
    t0: float | None = None,
    model: str = "galerkin",
) -> WKB:
    """Leading-order WKB approximation (eqs. 18-24) at nondimensional times ``t``.

    ``amplitude`` is the modal (aerostat) amplitude ``A0(t0)`` at the reference time
    ``t0`` (default: the first of ``t``); phase and mean frequency are measured from
    ``t0``. The phase is integrated by 8-point Gauss-Legendre quadrature between
    consecutive output times and breakpoints of the profile.
    """
    coef = coefficients(deployment.system.Ft, deployment.system.mt, model=model)
    t = deployment.check_times(np.atleast_1d(np.asarray(t, dtype=float)))
    if t.ndim != 1 or np.any(np.diff(t) <= 0):
        raise InputError("wkb: t must be one-dimensional and strictly increasing")
    t0 = float(t[0]) if t0 is None else float(deployment.check_times(t0))
    amp = float(amplitude)
    if not np.isfinite(amp):
        raise InputError("wkb: amplitude must be finite")
    ell = deployment.length(t)
    psi = coef.frequency(ell)
    phase = _cumulative_phase(deployment, coef, t, t0)
    dt = t - t0
    with np.errstate(divide="ignore", invalid="ignore"):
        psibar = np.where(dt != 0, phase / np.where(dt != 0, dt, 1.0), psi)
    l0 = float(deployment.length(t0))
    inv = coef.static_stiffness(ell) * coef.mass(ell)
    a0 = amp * float(coef.static_stiffness(l0) * coef.mass(l0)) ** 0.25
    A0 = a0 / inv**0.25
    energy = 0.5 * coef.static_stiffness(ell) * A0**2 / coef.scale
    return WKB(t=t, t0=t0, length=ell, frequency=psi, phase=phase, mean_frequency=psibar,
               envelope=A0, energy=energy, deflection=A0 * np.cos(phase), coefficients=coef)


def _cumulative_phase(deployment: Deployment, coef: Coefficients, t: np.ndarray,
                      t0: float) -> np.ndarray:
    """``int_t0^t psi dt`` at each ``t`` (signed: negative for ``t < t0``)."""
    bps = deployment.ppoly.x
    lo, hi = min(t0, float(t[0])), max(t0, float(t[-1]))
    nodes = np.unique(np.concatenate([t, [t0], bps[(bps > lo) & (bps < hi)]]))
    gx, gw = np.polynomial.legendre.leggauss(8)
    a, b = nodes[:-1], nodes[1:]
    tq = 0.5 * (a + b)[:, None] + 0.5 * (b - a)[:, None] * gx[None, :]
    seg = 0.5 * (b - a) * (coef.frequency(deployment.length(tq)) @ gw)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    cum -= cum[np.searchsorted(nodes, t0)]
    return cum[np.searchsorted(nodes, t)]
