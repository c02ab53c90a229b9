"""Compiled kernels of the nonlinear tether (numba, ``cache=True``).

Small pure functions on arrays, called by :class:`tetherdyn.nonlinear.NonlinearTether`
when the compiled path is selected (``kernels="numba"``, the default, or the
environment variable ``TETHERDYN_KERNELS``, as for :func:`tetherdyn.integrate.simulate`).
They do the element loops of the NumPy path in one call without temporaries; the two
paths agree to round-off (``tests/test_kernels.py``).

The environment (wind velocity and air density) is not evaluated here: the caller
evaluates the wind field and the atmosphere once, vectorised, at every altitude the
kernel needs (the quadrature points, and with the Jacobian the quadrature points of the
elements with either end node moved up or down by the finite-difference step), so any
wind field or atmosphere model works unchanged.

Kernels
-------
:func:`tether_forces`
    Internal force (elastic with slack, Kelvin-Voigt) minus the tether drag (Morison,
    3-point Gauss, on the wind relative to the material velocity) at the nodes
    ``0..n``, the element tensions and, on request, the block-tridiagonal derivatives
    with respect to the positions and the velocities (elastic analytic, drag by central
    differences per element, as the NumPy path).
:func:`static_tether_forces`
    The same element work for the static equilibrium (:mod:`tetherdyn.statics`): the
    elastic internal force with the statics' slack rule (a slack element carries no
    force and has a zero block), the tether drag on the wind relative to a given frame
    velocity and the pay-out transport, and the derivatives with respect to the
    positions only (drag by central differences in the 6 position unknowns of each
    element, as :mod:`tetherdyn.statics` does in NumPy).
:func:`add_inertia_and_weight`
    The nonlinear model's inertia and transport rows (mass, Coriolis ``2 Ldot``,
    ``Lddot`` and centripetal ``Ldot^2 / L`` terms) and its consistent tether weight,
    added in place to the element forces of :func:`tether_forces`.
:func:`free_banded`
    The free nodes' blocks in the banded storage of the statics' Newton solve.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["tether_forces", "add_inertia_and_weight", "static_tether_forces", "free_banded"]


@njit(cache=True, nogil=True)
def _element_drag(ra, rb, va, vb, ell, h, zeta0, L, Ld, u, rho, gs, gw, diam, cdn, cdt,
                  fa, fb):
    """Consistent nodal drag loads of one element into ``fa``, ``fb`` (3,) [N].

    ``u`` (nq, 3) the wind and ``rho`` (nq,) the air density at the quadrature points."""
    d0 = rb[0] - ra[0]
    d1 = rb[1] - ra[1]
    d2 = rb[2] - ra[2]
    dist = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    t0 = d0 / dist
    t1 = d1 / dist
    t2 = d2 / dist
    stretch = dist / ell
    for c in range(3):
        fa[c] = 0.0
        fb[c] = 0.0
    for k in range(gs.shape[0]):
        s = gs[k]
        cq = (1.0 - (zeta0 + s * h)) * Ld / L
        cqh = cq / h
        w0 = u[k, 0] - ((1.0 - s) * va[0] + s * vb[0] + cqh * d0)
        w1 = u[k, 1] - ((1.0 - s) * va[1] + s * vb[1] + cqh * d1)
        w2 = u[k, 2] - ((1.0 - s) * va[2] + s * vb[2] + cqh * d2)
        wts = w0 * t0 + w1 * t1 + w2 * t2
        n0 = w0 - wts * t0
        n1 = w1 - wts * t1
        n2 = w2 - wts * t2
        qd = 0.5 * rho[k] * diam * stretch
        cn = qd * cdn * math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
        ct = qd * cdt * math.pi * abs(wts) * wts
        f0 = cn * n0 + ct * t0
        f1 = cn * n1 + ct * t1
        f2 = cn * n2 + ct * t2
        ca = ell * gw[k] * (1.0 - s)
        cb = ell * gw[k] * s
        fa[0] += ca * f0
        fa[1] += ca * f1
        fa[2] += ca * f2
        fb[0] += cb * f0
        fb[1] += cb * f1
        fb[2] += cb * f2


@njit(cache=True, nogil=True)
def _drag_of(e, env, xa, xb, va, vb, ell, h, zeta0, L, Ld, u, rho, gs, gw, diam, cdn, cdt,
             ue, re, fa, fb):
    """:func:`_element_drag` of element ``e`` at the end positions ``xa, xb`` and frame
    velocities ``va, vb``, with wind and density set ``env`` of ``u``, ``rho`` (gathered
    into the work arrays ``ue``, ``re``); loads into ``fa``, ``fb``."""
    for k in range(gs.shape[0]):
        for c in range(3):
            ue[k, c] = u[env, k, e, c]
        re[k] = rho[env, k, e]
    _element_drag(xa, xb, va, vb, ell[e], h[e], zeta0[e], L, Ld, ue, re, gs, gw, diam, cdn,
                  cdt, fa, fb)


@njit(cache=True, nogil=True)
def _perturbed_set(kk, sgn):
    """Environment set of the difference in unknown ``kk`` (0-2 the first node's position,
    3-5 the second's, 6-11 velocities) of sign ``sgn`` (0: +, 1: -): only a node's
    altitude moves the quadrature points' altitudes (sets 1-4), else set 0."""
    if kk == 2:
        return 1 + sgn
    if kk == 5:
        return 3 + sgn
    return 0


@njit(cache=True, nogil=True)
def _add_difference(target, e, kk, step, fp, fm):
    """Subtract from the blocks ``target`` (3, n + 1, 3, 3) the central difference of the
    element's loads ``fp``, ``fm`` (2, 3) (at ``+step``, ``-step``) in unknown ``kk``
    (column ``kk % 3`` of node ``e`` or, for ``kk % 6 >= 3``, of node ``e + 1``)."""
    j = kk % 3
    for i in range(3):
        dfa = (fp[0, i] - fm[0, i]) / (2.0 * step)
        dfb = (fp[1, i] - fm[1, i]) / (2.0 * step)
        if (kk % 6) >= 3:                     # derivative w.r.t. node e + 1
            target[1, e, i, j] -= dfa         # row e, column e + 1
            target[0, e + 1, i, j] -= dfb
        else:
            target[0, e, i, j] -= dfa
            target[2, e, i, j] -= dfb         # row e + 1, column e


@njit(cache=True, nogil=True)
def tether_forces(r, rv, ell, h, zeta0, L, Ld, ea, ckv, bilateral, jac, drag, u, rho,
                  gs, gw, diam, cdn, cdt):
    """Tether forces and their derivatives; returns ``(F, T, Kq, Kv)``.

    ``r``, ``rv`` (n + 1, 3) node positions [m] and velocities at fixed zeta [m/s]
    (node 0 the winch); ``ell`` (ne,) unstretched element lengths [m], ``h``, ``zeta0``
    (ne,) element sizes and left nodes in zeta; ``L`` [m], ``Ld`` [m/s]; ``ea`` [N],
    ``ckv`` [N s]; ``bilateral``: compression carried too; ``jac``: the derivatives;
    ``drag``: tether drag on. ``u`` (5, nq, ne, 3) wind [m/s] and ``rho`` (5, nq, ne)
    density [kg/m^3] at the quadrature points: set 0 at the state, sets 1-4 (read only
    with ``jac``) with the element's first node moved by ``+dpos, -dpos`` in z, then its
    second node (``dpos = 1e-6 ell``). ``gs, gw`` the Gauss points and weights on [0, 1].

    ``F`` (n + 1, 3) [N]: internal force minus drag loads (the residual's share);
    ``T`` (ne,) element tensions [N] (elastic + Kelvin-Voigt); ``Kq``, ``Kv`` (3, n + 1,
    3, 3): ``dF/dq`` and ``dF/dv`` as blocks, [0] diagonal (node ``i``), [1] upper
    (row node ``e``, column ``e + 1``), [2] lower (row ``e + 1``, column ``e``).
    """
    nn = r.shape[0]
    ne = nn - 1
    nq = gs.shape[0]
    F = np.zeros((nn, 3))
    T = np.zeros(ne)
    Kq = np.zeros((3, nn, 3, 3))
    Kv = np.zeros((3, nn, 3, 3))
    Ke = np.zeros((3, 3))
    Ce = np.zeros((3, 3))
    tt = np.zeros(3)
    for e in range(ne):
        dist = 0.0
        for c in range(3):
            tt[c] = r[e + 1, c] - r[e, c]
            dist += tt[c] * tt[c]
        dist = math.sqrt(dist)
        for c in range(3):
            tt[c] /= dist
        stretch = dist / ell[e]
        taut = stretch > 1.0
        Te = ea * (stretch - 1.0)
        if not bilateral and not taut:
            Te = 0.0
        if jac:
            for i in range(3):
                for j in range(3):
                    p = tt[i] * tt[j]
                    Ke[i, j] = (ea / ell[e]) * p + (Te / dist) * ((1.0 if i == j else 0.0) - p)
                    Ce[i, j] = 0.0
        Td = 0.0
        if ckv > 0.0:
            rate = 0.0
            for c in range(3):
                rate += tt[c] * (rv[e + 1, c] - rv[e, c])
            rate = rate / ell[e] - stretch * Ld / L
            if taut:
                Td = ckv * rate
            if jac and taut:
                # dTd/dx = (ckv / ell) (P dv / dist - (Ld / L) t), P = I - t t
                tdv = 0.0
                for c in range(3):
                    tdv += tt[c] * (rv[e + 1, c] - rv[e, c])
                for j in range(3):
                    dvj = rv[e + 1, j] - rv[e, j]
                    dT = (ckv / ell[e]) * ((dvj - tt[j] * tdv) / dist - (Ld / L) * tt[j])
                    for i in range(3):
                        p = tt[i] * tt[j]
                        Ke[i, j] += tt[i] * dT + (Td / dist) * ((1.0 if i == j else 0.0) - p)
                        Ce[i, j] = (ckv / ell[e]) * p
        Tall = Te + Td
        T[e] = Tall
        for c in range(3):
            F[e, c] -= Te * tt[c]
            F[e + 1, c] += Te * tt[c]
        if ckv > 0.0:
            for c in range(3):
                F[e, c] -= Td * tt[c]
                F[e + 1, c] += Td * tt[c]
        if jac:
            for i in range(3):
                for j in range(3):
                    k = Ke[i, j]
                    Kq[0, e + 1, i, j] += k
                    Kq[0, e, i, j] += k
                    Kq[1, e, i, j] -= k
                    Kq[2, e, i, j] -= k
                    cv = Ce[i, j]
                    Kv[0, e + 1, i, j] += cv
                    Kv[0, e, i, j] += cv
                    Kv[1, e, i, j] -= cv
                    Kv[2, e, i, j] -= cv
    if not drag:
        return F, T, Kq, Kv
    fa = np.zeros(3)
    fb = np.zeros(3)
    fp = np.zeros((2, 3))
    fm = np.zeros((2, 3))
    x = np.zeros((4, 3))
    ue = np.zeros((nq, 3))
    re = np.zeros(nq)
    for e in range(ne):
        _drag_of(e, 0, r[e], r[e + 1], rv[e], rv[e + 1], ell, h, zeta0, L, Ld, u, rho, gs,
                 gw, diam, cdn, cdt, ue, re, fa, fb)
        for c in range(3):
            F[e, c] -= fa[c]
            F[e + 1, c] -= fb[c]
        if not jac:
            continue
        # central differences in the 12 element unknowns (ra, rb, va, vb)
        dpos = 1e-6 * ell[e]
        km = nq // 2
        rel = 0.0
        for c in range(3):
            w = u[0, km, e, c] - 0.5 * (rv[e, c] + rv[e + 1, c])
            rel += w * w
        dvel = 1e-6 * max(1.0, math.sqrt(rel) + abs(Ld))
        for kk in range(12):
            step = dpos if kk < 6 else dvel
            for sgn in range(2):
                for c in range(3):
                    x[0, c] = r[e, c]
                    x[1, c] = r[e + 1, c]
                    x[2, c] = rv[e, c]
                    x[3, c] = rv[e + 1, c]
                x[kk // 3, kk % 3] += step if sgn == 0 else -step
                _drag_of(e, _perturbed_set(kk, sgn), x[0], x[1], x[2], x[3], ell, h, zeta0,
                         L, Ld, u, rho, gs, gw, diam, cdn, cdt, ue, re, fa, fb)
                out = fp if sgn == 0 else fm
                for c in range(3):
                    out[0, c] = fa[c]
                    out[1, c] = fb[c]
            _add_difference(Kq if kk < 6 else Kv, e, kk, step, fp, fm)
    return F, T, Kq, Kv



@njit(cache=True, nogil=True)
def static_tether_forces(r, rv, ell, h, zeta0, L, Ld, ea, jac, drag, u, rho, gs, gw,
                         diam, cdn, cdt):
    """Static tether forces and their position derivatives; returns ``(F, T, Kq)``.

    Arguments as :func:`tether_forces` (no internal damping; compression is never
    carried). ``rv`` (n + 1, 3) [m/s] is the frame velocity ``r_t`` of the nodes (zeros
    in statics, ``Ldot R_L`` in a steady pay-out) and is held fixed in the derivatives;
    ``u`` (5, nq, ne, 3) [m/s], ``rho`` (5, nq, ne) [kg/m^3] as for
    :func:`tether_forces` (sets 1-4 read only with ``jac``).

    ``F`` (n + 1, 3) [N]: elastic internal force minus drag loads; ``T`` (ne,) the
    element tensions [N] (0 when slack); ``Kq`` (3, n + 1, 3, 3): ``dF/dq`` as blocks in
    the layout of :func:`tether_forces`, the elastic part ``(EA/ell) t t + (T/|d|)(I - t
    t)`` of taut elements and 0 of slack ones (the exact derivative), the drag part by
    central differences with the step ``1e-6 ell``.
    """
    nn = r.shape[0]
    ne = nn - 1
    nq = gs.shape[0]
    F = np.zeros((nn, 3))
    T = np.zeros(ne)
    Kq = np.zeros((3, nn, 3, 3))
    tt = np.zeros(3)
    for e in range(ne):
        dist = 0.0
        for c in range(3):
            tt[c] = r[e + 1, c] - r[e, c]
            dist += tt[c] * tt[c]
        dist = math.sqrt(dist)
        for c in range(3):
            tt[c] /= dist
        stretch = dist / ell[e]
        if not stretch > 1.0:
            continue                    # slack: no force, zero block
        Te = ea * (stretch - 1.0)
        T[e] = Te
        for c in range(3):
            F[e, c] -= Te * tt[c]
            F[e + 1, c] += Te * tt[c]
        if jac:
            for i in range(3):
                for j in range(3):
                    p = tt[i] * tt[j]
                    k = (ea / ell[e]) * p + (Te / dist) * ((1.0 if i == j else 0.0) - p)
                    Kq[0, e + 1, i, j] += k
                    Kq[0, e, i, j] += k
                    Kq[1, e, i, j] -= k
                    Kq[2, e, i, j] -= k
    if not drag:
        return F, T, Kq
    fa = np.zeros(3)
    fb = np.zeros(3)
    fp = np.zeros((2, 3))
    fm = np.zeros((2, 3))
    xa = np.zeros(3)
    xb = np.zeros(3)
    ue = np.zeros((nq, 3))
    re = np.zeros(nq)
    for e in range(ne):
        _drag_of(e, 0, r[e], r[e + 1], rv[e], rv[e + 1], ell, h, zeta0, L, Ld, u, rho, gs,
                 gw, diam, cdn, cdt, ue, re, fa, fb)
        for c in range(3):
            F[e, c] -= fa[c]
            F[e + 1, c] -= fb[c]
        if not jac:
            continue
        # central differences in the 6 element positions (ra, rb), velocities fixed
        step = 1e-6 * ell[e]
        for kk in range(6):
            for sgn in range(2):
                for c in range(3):
                    xa[c] = r[e, c]
                    xb[c] = r[e + 1, c]
                dx = step if sgn == 0 else -step
                if kk < 3:
                    xa[kk] += dx
                else:
                    xb[kk - 3] += dx
                _drag_of(e, _perturbed_set(kk, sgn), xa, xb, rv[e], rv[e + 1], ell, h,
                         zeta0, L, Ld, u, rho, gs, gw, diam, cdn, cdt, ue, re, fa, fb)
                out = fp if sgn == 0 else fm
                for c in range(3):
                    out[0, c] = fa[c]
                    out[1, c] = fb[c]
            _add_difference(Kq, e, kk, step, fp, fm)
    return F, T, Kq


@njit(cache=True, nogil=True)
def free_banded(Kq):
    """Banded storage (11, 3n) of the free nodes' blocks of ``Kq`` (3, n + 1, 3, 3).

    ``Kq`` in the layout of :func:`static_tether_forces` (node 0, the winch, is dropped);
    the storage of :func:`tetherdyn.statics.blocks_to_banded` (``kl = ku = 5``,
    unknowns interleaved ``3 p + c`` for the free node ``p + 1``)."""
    n = Kq.shape[1] - 1
    ab = np.zeros((11, 3 * n))
    for p in range(n):
        for a in range(3):
            for b in range(3):
                ab[5 + a - b, 3 * p + b] = Kq[0, p + 1, a, b]
                if p < n - 1:
                    ab[2 + a - b, 3 * (p + 1) + b] = Kq[1, p + 1, a, b]
                    ab[8 + a - b, 3 * p + b] = Kq[2, p + 1, a, b]
    return ab


@njit(cache=True, nogil=True)
def add_inertia_and_weight(R, q, v, a, mb, tr, cf, rho_a, L, Ld, Ldd, m01, t01, c01, w,
                           ell):
    """Add to ``R`` (n + 1, 3) [N], in place, the inertia and transport rows and the
    consistent tether weight of the nonlinear model's residual.

    Free rows ``1..n``: ``rho_a (L M a + 2 Ld T v) + C q`` with ``C = rho_a (Ldd T -
    (Ld^2 / L) Cf)``, for the tridiagonal banded (3, n) mass ``mb``, transport ``tr`` and
    centrifugal ``cf`` matrices (the layout of :func:`tetherdyn.statics.fem_matvec`);
    row 0 (the winch) ``rho_a (L m01 a_1 + 2 Ld t01 v_1 + Ldd t01 q_1 - (Ld^2 / L) c01
    q_1)``; the weight ``w ell_e / 2`` [N] of each element (``w`` [N/m], ``ell`` (n,)
    [m]) on the vertical of both its nodes. ``q, v, a`` (n, 3) free-node positions [m],
    velocities [m/s] and accelerations [m/s^2]; ``L`` [m], ``Ld`` [m/s], ``Ldd`` [m/s^2].
    The NumPy path's arithmetic in one pass (equal to round-off)."""
    n = q.shape[0]
    cen = Ld * Ld / L
    for j in range(n):
        for c in range(3):
            ym = mb[1, j] * a[j, c]
            yt = tr[1, j] * v[j, c]
            cd = rho_a * (Ldd * tr[1, j] - cen * cf[1, j])
            yc = cd * q[j, c]
            if j < n - 1:
                ym += mb[0, j + 1] * a[j + 1, c]
                yt += tr[0, j + 1] * v[j + 1, c]
                cu = rho_a * (Ldd * tr[0, j + 1] - cen * cf[0, j + 1])
                yc += cu * q[j + 1, c]
            if j > 0:
                ym += mb[2, j - 1] * a[j - 1, c]
                yt += tr[2, j - 1] * v[j - 1, c]
                cl = rho_a * (Ldd * tr[2, j - 1] - cen * cf[2, j - 1])
                yc += cl * q[j - 1, c]
            R[j + 1, c] += rho_a * (L * ym + 2.0 * Ld * yt) + yc
    for c in range(3):
        R[0, c] += rho_a * (L * m01 * a[0, c] + 2.0 * Ld * t01 * v[0, c]
                            + Ldd * t01 * q[0, c] - cen * c01 * q[0, c])
    for e in range(ell.shape[0]):
        half = 0.5 * w * ell[e]
        R[e, 2] += half
        R[e + 1, 2] += half
