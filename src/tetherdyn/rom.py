"""One-mode reduced-order model and its WKB asymptotics (paper section III).

This module is the package's nondimensional namespace for researchers: like the
paper's section III it works in the paper's variables throughout (``l``, ``tbar``,
``eta = y / L0``, :mod:`tetherdyn.system`), and its time arguments say so
(``t_span_nondim``, ``t_eval_nondim``). Its entry from a dimensional model is
:func:`compare_with_fe`, which takes a :class:`~tetherdyn.model.Tether` and an SI state.

One-mode model (paper eq. 14)
-----------------------------
The deflection is approximated by one assumed mode, ``eta(z, t) = W(z) q(t)`` with
``W = sin(pi z / 2)`` (paper eq. 13, ``W(0) = 0``, ``W(1) = 1``, so ``q`` is the
aerostat's deflection). Putting ``W`` for both the test and the trial function into
the finite-element weak form (docs/theory.md section 2; the integrands :data:`tetherdyn.fem.FORMS`)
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

Comparison with the finite elements (paper Figs. 2-5)
-----------------------------------------------------
:func:`compare_with_fe` runs the finite elements from their first mode and sets the
one-mode model and WKB beside them: envelopes of the aerostat's deflection (Fig. 2),
the first natural frequency ``Im lam_1`` of the frozen system from
:func:`tetherdyn.stability.eigenvalues` against ``psi`` and ``psibar`` (Fig. 3), the
first mode shape against ``sin(pi z / 2)`` (Fig. 4) and the energy of the first mode
(:class:`FirstMode` defines it) against eq. 24 (Fig. 5); :func:`discrepancies` sums
them up in numbers. :func:`tetherdyn.scenario.comparison_from_scenario` does the same
from a scenario file (section ``[rom]``); :func:`tetherdyn.plots.comparison_figures`
draws them and :mod:`tetherdyn.paper.figures` makes the paper's Figs. 2-5 of them.

Everything here is nondimensional (docs/theory.md section 1): times ``tbar``, frequencies per
unit ``tbar``, deflections ``/L0``, energies ``/(F L0)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from . import banded, fem, stability
from .deployment import Deployment
from .envelope import envelope
from .errors import InputError, IntegrationError, require_finite
from .integrate import simulate
from .model import Tether
from .qep import qep_eigenvalues

__all__ = [
    "MODELS",
    "DISCREPANCIES",
    "FirstMode",
    "first_mode",
    "Comparison",
    "output_times",
    "compare_with_fe",
    "tip_peaks",
    "discrepancies",
    "assumed_mode",
    "assumed_mode_slope",
    "projection",
    "Coefficients",
    "coefficients",
    "OneModeSolution",
    "one_mode_response",
    "WKB",
    "wkb",
    "discrepancy_table",
]

MODELS = ("galerkin", "paper")

_QUAD_X, _QUAD_W = np.polynomial.legendre.leggauss(32)   # smooth integrands: ~1e-16


def assumed_mode(z) -> np.ndarray:
    """Assumed mode ``W(z) = sin(pi z / 2)`` (paper eq. 13), ``z`` in ``[0, 1]``."""
    return np.sin(0.5 * np.pi * np.asarray(z, dtype=float))


def assumed_mode_slope(z) -> np.ndarray:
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
    W, dW = assumed_mode(z), assumed_mode_slope(z)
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

    def mass(self, l) -> np.ndarray:
        """``mass_length l + mass_tip mt`` (the paper's ``2 mt + l``)."""
        return self.mass_length * np.asarray(l, dtype=float) + self.mass_tip * self.mt

    def damping(self, ldot) -> np.ndarray:
        """``damping_coefficient ldot`` (the paper's ``ldot``)."""
        return self.damping_coefficient * np.asarray(ldot, dtype=float)

    def static_stiffness(self, l) -> np.ndarray:
        """``alpha / l + gamma``: the stiffness without the deployment terms."""
        return self.alpha / np.asarray(l, dtype=float) + self.gamma

    def stiffness(self, l, ldot, lddot) -> np.ndarray:
        """Full stiffness coefficient of ``q`` in eq. 14."""
        l = np.asarray(l, dtype=float)
        ldot = np.asarray(ldot, dtype=float)
        lddot = np.asarray(lddot, dtype=float)
        return (self.chi * lddot + self.kappa * lddot / l + self.delta * ldot**2 / l**2
                + self.alpha / l + self.beta * ldot**2 / l + self.gamma)

    def frequency(self, l) -> np.ndarray:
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
    tip = float(assumed_mode(1.0)) ** 2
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
    t_span_nondim: tuple[float, float] | None = None,
    t_eval_nondim=None,
    rtol: float = 1e-10,
    atol: float | None = None,
) -> OneModeSolution:
    """Integrate the one-mode equation (eq. 14) from ``q(t0) = q0``, ``q'(t0) = v0``.

    Any deployment profile; ``t_span_nondim`` defaults to its horizon, ``t_eval_nondim`` (output
    times, nondimensional) to 4001 equally spaced instants. Eighth-order Runge-Kutta
    (DOP853) with relative tolerance ``rtol`` and absolute tolerance ``atol``
    (default ``1e-12`` times the initial amplitude).
    """
    q0, v0 = require_finite("q0", q0), require_finite("v0", v0)
    coef = coefficients(deployment.system.Ft, deployment.system.mt, model=model)
    t0, t1 = t_span_nondim if t_span_nondim is not None else deployment.horizon_nondim
    deployment.check_times_nondim([t0, t1])
    if not t1 > t0:
        raise InputError("one-mode model: t_span_nondim must be increasing")
    t_out = (np.linspace(t0, t1, 4001) if t_eval_nondim is None
             else deployment.check_times_nondim(t_eval_nondim))
    tol = 1e-12 * max(1.0, abs(t1))
    if (t_out.ndim != 1 or t_out.size == 0 or np.any(np.diff(t_out) <= 0)
            or t_out[0] < t0 - tol or t_out[-1] > t1 + tol):
        raise InputError("one-mode model: t_eval_nondim must increase within t_span_nondim")
    t_out = np.clip(t_out, t0, t1)
    q0 = float(q0)
    v0 = float(v0)
    if atol is None:
        atol = 1e-12 * max(abs(q0), abs(v0), 1e-300)

    def rhs(t, y):
        ell, ld, ldd = deployment.state_nondim(t)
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
        if sel.size:
            ys.append(r.sol(sel).reshape(2, -1))
        y = r.y[:, -1]
    t = t_out
    Y = np.concatenate(ys, axis=1)
    ell, ld, ldd = deployment.state_nondim(t)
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
    t = deployment.check_times_nondim(np.atleast_1d(np.asarray(t, dtype=float)))
    if t.ndim != 1 or t.size == 0 or np.any(np.diff(t) <= 0):
        raise InputError("wkb: t must be one-dimensional, non-empty and strictly increasing")
    t0 = float(t[0]) if t0 is None else float(deployment.check_times_nondim(t0))
    amp = float(amplitude)
    if not np.isfinite(amp):
        raise InputError("wkb: amplitude must be finite")
    ell = deployment.length_nondim(t)
    psi = coef.frequency(ell)
    phase = _cumulative_phase(deployment, coef, t, t0)
    dt = t - t0
    with np.errstate(divide="ignore", invalid="ignore"):
        psibar = np.where(dt != 0, phase / np.where(dt != 0, dt, 1.0), psi)
    l0 = float(deployment.length_nondim(t0))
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
    seg = 0.5 * (b - a) * (coef.frequency(deployment.length_nondim(tq)) @ gw)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    cum -= cum[np.searchsorted(nodes, t0)]
    return cum[np.searchsorted(nodes, t)]


# ---------------------------------------------------------- finite-element first mode
@dataclass(frozen=True, eq=False)
class FirstMode:
    """The first mode of the frozen finite-element system along a run (nondimensional).

    ``t`` (nt,) instants; ``lam`` (nt,) first eigenvalue (``Im >= 0``) from
    :func:`tetherdyn.stability.eigenvalues`; ``frequency = Im lam``; ``shape`` (nt, n)
    right eigenvector scaled to tip deflection 1 (complex; nearly real for slow
    deployments); ``q``, ``v`` (nt, n) the first-mode part of the state; ``energy``
    (nt,) its energy (paper eq. 25 on ``q``, ``v``).

    Definition of the energy of the first mode. At each instant ``l, ldot, lddot`` are
    frozen and the state ``z = (q, v)`` of ``B z' = A z`` (``A = [[0, I], [-K, -G]]``,
    ``B = diag(I, M)``) is split by the spectral projector onto the invariant subspace
    of the first conjugate pair ``lam, conj(lam)``::

        c  = y^T (M v - K q / lam) / (y^T (2 lam M + G) x)
        q1 = 2 Re(c x),   v1 = 2 Re(c lam x)
        E1 = 1/2 v1^T M v1 + 1/2 q1^T K q1

    with ``x``, ``y`` the right and left eigenvectors of ``lam^2 M + lam G + K``
    (``y^T (lam^2 M + lam G + K) = 0``). Why this and not an ``M``-orthogonal
    projection: ``G`` is not symmetric (its symmetric part is the deployment's
    damping ``ldot int N_a N_b``, its skew part the gyroscopic coupling) and ``K`` is
    not symmetric when ``lddot != 0``, so the eigenvectors are not ``M``-orthogonal and
    an ``M``-projection would mix modes; the bi-orthogonal (left/right) projection is
    the exact modal decomposition of the frozen non-self-adjoint system. When ``G = 0``
    and ``K`` is symmetric it reduces to the ``M``-orthogonal projection
    ``q1 = phi (phi^T M q) / (phi^T M phi)`` and ``E1 = 1/2 m1 q1'^2 + 1/2 k1 q1^2``
    with modal mass ``phi^T M phi`` and stiffness ``phi^T K phi``. The energy is the
    paper's (eq. 25) evaluated on the first-mode part of the state, so it is directly
    comparable with the one-mode energy (eq. 24).
    """

    t: np.ndarray
    lam: np.ndarray
    shape: np.ndarray
    q: np.ndarray
    v: np.ndarray
    energy: np.ndarray

    @property
    def frequency(self) -> np.ndarray:
        """``Im lam`` (nondimensional angular frequency)."""
        return self.lam.imag


def first_mode(tether: Tether, t, q, v) -> FirstMode:
    """Project finite-element states ``q``, ``v`` (nt, n) at nondimensional times ``t``
    onto the first mode of ``tether`` (its mass lumping, no tip loads in the analysis of
    the paper's section III).

    See :class:`FirstMode` for the definition. Eigenvalues and right eigenvectors come
    from :func:`tetherdyn.stability.eigenvalues` (dense solver, first mode tracked);
    the left eigenvectors from the transposed problem.
    """
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    disc = tether.disc
    if q.shape != (t.size, disc.n) or v.shape != q.shape:
        raise InputError(f"first_mode: q and v must have shape ({t.size}, {disc.n})")
    hist = stability.eigenvalues(tether, tether.system.time_to_si(t), k=1, method="dense",
                                 vectors=True)
    lam = hist.lam_nondim[:, 0]
    X = hist.vectors[:, :, 0]
    mats = tether.matrices_nondim(t)
    q1 = np.empty_like(q)
    v1 = np.empty_like(v)
    energy = np.empty(t.size)
    for i in range(t.size):
        M, G, K = mats.M[i], mats.G[i], mats.K[i]
        lamL, Y = qep_eigenvalues(banded.transpose(M), banded.transpose(G),
                                  banded.transpose(K), 1, method="dense")
        y = Y[:, int(np.argmin(np.abs(lamL - lam[i])))]
        x = X[i]
        Mc, Gc, Kc = (A.astype(complex) for A in (M, G, K))
        den = y @ (2 * lam[i] * banded.matvec(Mc, x) + banded.matvec(Gc, x))
        c = (y @ (banded.matvec(Mc, v[i].astype(complex))
                  - banded.matvec(Kc, q[i].astype(complex)) / lam[i])) / den
        q1[i] = 2 * np.real(c * x)
        v1[i] = 2 * np.real(c * lam[i] * x)
        kin, pot = fem.energies(M, K, q1[i], v1[i])
        energy[i] = kin + pot
    shape = X / X[:, -1:]
    return FirstMode(t=t, lam=lam, shape=shape, q=q1, v=v1, energy=energy)


# ------------------------------------------------------------- comparison with the FE
@dataclass(frozen=True, eq=False)
class Comparison:
    """Finite elements, one-mode model and WKB on one deployment (paper Figs. 2-5).

    Time series on ``t`` (nt,): ``length``; ``fe_tip`` and ``fe_envelope`` (FE aerostat
    deflection and its envelope); ``rom_q`` and ``rom_envelope`` (integrated one-mode
    model); ``wkb`` (:class:`WKB`: ``envelope`` A0, ``frequency`` psi,
    ``mean_frequency`` psibar, ``energy``). On the modal instants ``t_modal``:
    ``modal`` (:class:`FirstMode` of the FE run: frequency, shape, energy),
    ``wkb_modal`` (WKB at the same instants) and ``rom_energy``. Mode shape at the
    start (Fig. 4): ``z`` (free nodes), ``fe_shape`` (real part, tip = 1),
    ``assumed_shape`` ``sin(pi z / 2)``. At the peaks of the FE tip deflection (at
    most ``modal_instants`` of them, evenly picked): ``t_peaks``, ``modal_peaks`` and
    ``wkb_peaks``, the same phase of every cycle, so the first-mode energy there is
    free of its within-cycle oscillation. :attr:`discrepancies` gives the numbers of
    :func:`discrepancies`. Nondimensional throughout.
    """

    t: np.ndarray
    length: np.ndarray
    fe_tip: np.ndarray
    fe_envelope: np.ndarray
    rom_q: np.ndarray
    rom_envelope: np.ndarray
    wkb: WKB
    t_modal: np.ndarray
    modal: FirstMode
    wkb_modal: WKB
    rom_energy: np.ndarray
    z: np.ndarray
    fe_shape: np.ndarray
    assumed_shape: np.ndarray
    deployment: Deployment
    model: str
    t_peaks: np.ndarray | None = None
    modal_peaks: FirstMode | None = None
    wkb_peaks: WKB | None = None

    @property
    def discrepancies(self) -> dict[str, float]:
        """The numbers of :data:`DISCREPANCIES` (see :func:`discrepancies`)."""
        return discrepancies(self)


def output_times(deployment: Deployment, *, samples_per_period: float = 40.0,
                 minimum: int = 2001, t_span_nondim: tuple[float, float] | None = None,
                 model: str = "galerkin") -> np.ndarray:
    """Equally spaced instants resolving the one-mode period everywhere on the horizon.

    ``samples_per_period`` samples in the shortest one-mode period ``2 pi / max psi``
    (enough for the peak envelope: parabolic peaks err by ``O((2 pi / 40)^4)``).
    """
    coef = coefficients(deployment.system.Ft, deployment.system.mt, model=model)
    t0, t1 = t_span_nondim if t_span_nondim is not None else deployment.horizon_nondim
    lmin, _ = deployment.minimum_length_nondim()
    psi_max = float(coef.frequency(lmin))
    n = max(int(minimum), int(np.ceil((t1 - t0) * psi_max / (2 * np.pi) * samples_per_period)))
    return np.linspace(t0, t1, n + 1)


def compare_with_fe(
    tether: Tether,
    deflection_m: np.ndarray,
    velocity_m_s: np.ndarray | None = None,
    *,
    model: str = "galerkin",
    t_span_s: tuple[float, float] | None = None,
    samples_per_period: float = 40.0,
    modal_instants: int = 200,
    envelope_method: str = "peaks",
    method: str | None = None,
    rtol: float = 1e-7,
    atol: float | None = None,
    callback=None,
) -> Comparison:
    """Run ``tether`` from an initial state and compare it with the one-mode model and WKB.

    ``deflection_m``, ``velocity_m_s`` (n,) are the FE initial state (normally the first
    mode of the frozen system at the start, :func:`tetherdyn.initial.mode`); the
    one-mode model starts from the same aerostat deflection and velocity, WKB from the
    same amplitude. The FE run uses :func:`tetherdyn.integrate.simulate` (``method``,
    ``rtol``, ``atol``; default absolute tolerance ``1e-9`` of the tip amplitude);
    envelopes use :func:`tetherdyn.envelope.envelope` (``envelope_method``); the FE
    first mode is evaluated at ``modal_instants`` equally spaced instants
    (:func:`first_mode`) with the tether's mass lumping. The comparison itself is in the
    paper's nondimensional variables (its section III).
    """
    if not isinstance(tether, Tether):
        raise InputError("compare_with_fe: the first argument must be a Tether")
    deployment = tether.deployment
    disc = tether.disc
    s = tether.system
    q0 = s.length_to_nondim(np.asarray(deflection_m, dtype=float).reshape(-1))
    v0 = (np.zeros_like(q0) if velocity_m_s is None
          else np.asarray(velocity_m_s, dtype=float).reshape(-1) / s.velocity_scale)
    if q0.shape != (disc.n,) or v0.shape != (disc.n,):
        raise InputError(f"compare_with_fe: the initial state must have {disc.n} entries")
    amp = float(q0[-1])
    if amp == 0.0:
        raise InputError("compare_with_fe: the initial aerostat deflection must be non-zero")
    span = None if t_span_s is None else tuple(float(s.time_to_nondim(x)) for x in t_span_s)
    t = output_times(deployment, samples_per_period=samples_per_period, t_span_nondim=span,
                     model=model)
    opts = dict(t_span_s=(float(s.time_to_si(t[0])), float(s.time_to_si(t[-1]))),
                t_eval_s=s.time_to_si(t), rtol=rtol,
                atol=1e-9 * abs(amp) if atol is None else atol,
                slope_limit_rad=None, callback=callback)
    if method is not None:
        opts["method"] = method
    sol = simulate(tether, deflection_m, velocity_m_s, **opts)
    if sol.status != 0:
        raise IntegrationError(f"finite-element run stopped early: {sol.message}")
    t = sol.t_nondim
    fe_tip = sol.tip_nondim[:, 0]
    rom = one_mode_response(deployment, amp, float(v0[-1]), model=model, t_eval_nondim=t,
                            t_span_nondim=(t[0], t[-1]))
    w = wkb(deployment, t, amplitude=amp, model=model)
    fe_env = envelope(t, fe_tip, method=envelope_method)
    rom_env = envelope(t, rom.q, method=envelope_method)
    idx = np.unique(np.linspace(0, t.size - 1, max(2, int(modal_instants))).round().astype(int))
    tm = t[idx]
    modal = first_mode(tether, tm, sol.q_nondim[idx, :, 0], sol.v_nondim[idx, :, 0])
    wm = wkb(deployment, tm, amplitude=amp, model=model, t0=float(t[0]))
    pk = tip_peaks(fe_tip)
    if pk.size > modal_instants:
        pk = pk[np.unique(np.linspace(0, pk.size - 1, max(2, int(modal_instants)))
                          .round().astype(int))]
    tp = t[pk]
    modal_pk = first_mode(tether, tp, sol.q_nondim[pk, :, 0], sol.v_nondim[pk, :, 0]) \
        if pk.size else None
    wkb_pk = wkb(deployment, tp, amplitude=amp, model=model, t0=float(t[0])) \
        if pk.size else None
    z = disc.mesh.free_nodes
    return Comparison(
        t=t, length=sol.length_nondim, fe_tip=fe_tip, fe_envelope=fe_env, rom_q=rom.q,
        rom_envelope=rom_env, wkb=w, t_modal=tm, modal=modal, wkb_modal=wm,
        rom_energy=rom.energy[idx], z=z, fe_shape=np.real(modal.shape[0]),
        assumed_shape=assumed_mode(z), deployment=deployment, model=model,
        t_peaks=tp, modal_peaks=modal_pk, wkb_peaks=wkb_pk,
    )


def tip_peaks(x: np.ndarray) -> np.ndarray:
    """Indices of the local maxima of ``|x|`` (the peaks of both signs of the tip
    deflection), first and last samples excluded."""
    a = np.abs(np.asarray(x, dtype=float))
    if a.size < 3:
        return np.zeros(0, dtype=int)
    return np.flatnonzero((a[1:-1] >= a[:-2]) & (a[1:-1] > a[2:])) + 1


DISCREPANCIES = {
    "envelope_fe_wkb": "max |A_FE / A0 - 1|, FE envelope against the WKB envelope",
    "envelope_fe_rom": "max |A_FE / A_ROM - 1|, FE envelope against the one-mode envelope",
    "envelope_rom_wkb": "max |A_ROM / A0 - 1|, one-mode envelope against WKB",
    "frequency_psi": "max |psi / omega_FE - 1|, WKB frequency against FE Im(lam_1)",
    "frequency_psibar": "max |psibar / omega_FE - 1|, the paper's mean frequency against FE",
    "energy_fe_wkb": "max |E_WKB / E_FE - 1|, WKB energy against FE first-mode energy",
    "energy_growth_fe_wkb": "max |(E_WKB/E_WKB(0)) / (E_FE/E_FE(0)) - 1|, relative change, "
                            "at equally spaced instants (includes the FE energy's "
                            "within-cycle oscillation, of relative size ~ ldot/(2 l omega))",
    "energy_growth_fe_wkb_peaks": "the same relative change sampled at the peaks of the FE "
                                  "tip deflection (one phase per cycle: the cycle trend), "
                                  "normalised at the first peak",
    "energy_rom_wkb": "max |E_ROM / E_WKB - 1|, one-mode energy against WKB",
    "shape_max_difference": "max |phi_FE - sin(pi z/2)| at the start (tip-normalised)",
}
"""Names and definitions of the numbers :func:`discrepancies` returns (all relative,
maxima over the run, except the mode-shape difference)."""


def discrepancies(c: Comparison) -> dict[str, float]:
    """The discrepancy numbers of :data:`DISCREPANCIES` for a :class:`Comparison`."""

    def rel(a, b):
        r = np.abs(np.asarray(a) / np.asarray(b) - 1.0)
        r = r[np.isfinite(r)]
        return float(np.max(r)) if r.size else float("nan")

    e_fe, e_w = c.modal.energy, c.wkb_modal.energy
    return {
        "envelope_fe_wkb": rel(c.fe_envelope, c.wkb.envelope),
        "envelope_fe_rom": rel(c.fe_envelope, c.rom_envelope),
        "envelope_rom_wkb": rel(c.rom_envelope, c.wkb.envelope),
        "frequency_psi": rel(c.wkb_modal.frequency, c.modal.frequency),
        "frequency_psibar": rel(c.wkb_modal.mean_frequency, c.modal.frequency),
        "energy_fe_wkb": rel(e_w, e_fe),
        "energy_growth_fe_wkb": rel(e_w / e_w[0], e_fe / e_fe[0]),
        "energy_growth_fe_wkb_peaks": _peak_energy_growth(c),
        "energy_rom_wkb": rel(c.rom_energy, e_w),
        "shape_max_difference": float(np.max(np.abs(c.fe_shape - c.assumed_shape))),
    }


def _peak_energy_growth(c: Comparison) -> float:
    """``max |(E_WKB/E_WKB(p0)) / (E_FE/E_FE(p0)) - 1|`` over the tip-deflection peaks."""
    if c.modal_peaks is None or c.wkb_peaks is None or c.t_peaks.size < 2:
        return float("nan")
    e_fe, e_w = c.modal_peaks.energy, c.wkb_peaks.energy
    r = np.abs((e_w / e_w[0]) / (e_fe / e_fe[0]) - 1.0)
    r = r[np.isfinite(r)]
    return float(np.max(r)) if r.size else float("nan")


def discrepancy_table(rows: dict[str, dict[str, float]]) -> str:
    """Plain-text table of discrepancies, one row per case (name -> numbers)."""
    keys = list(DISCREPANCIES)
    width = max([4] + [len(k) for k in rows])
    col = max(20, *(len(k) for k in keys))
    head = "case".ljust(width) + "".join(f"  {k:>{col}s}" for k in keys)
    lines = [head]
    for name, d in rows.items():
        lines.append(name.ljust(width) + "".join(f"  {d[k]:{col}.4g}" for k in keys))
    lines.append("")
    lines.extend(f"{k}: {v}" for k, v in DISCREPANCIES.items())
    return "\n".join(lines)
