"""Compiled kernels of the time integrator (numba, ``cache=True``).

Small pure functions on arrays, called by the steppers and the driver of
:mod:`tetherdyn.integrate` when the compiled path is selected (see that module's
docstring for the ``kernels=`` option and the ``TETHERDYN_KERNELS`` environment
variable). Each one does what a few lines of NumPy do on the pure-NumPy path, in one
call without temporaries; the two paths agree to round-off (``tests/test_kernels.py``).

Matrices come as ``coef`` (rows, nb) and ``basis`` (nb, 3 n): row ``r`` of the step
matrices is ``coef[r] @ basis``, each a tridiagonal matrix in the banded ``(3, n)``
storage of :mod:`tetherdyn.banded` (``basis`` is the model's constant basis, see
:meth:`tetherdyn.model.Tether.combine_coefficients`; a model without one passes its
formed rows as ``basis`` with ``coef`` the identity).

Kernels
-------
:func:`gauss4_attempt`
    A whole ``gauss4`` attempt in one call: the per-instant coefficients at the stage
    times (from the deployment polynomial, :func:`instants`, or given), the stage
    matrices from the constant basis, one step or step doubling (three solves) and the
    error estimate ``(q1 - qc) / 15``. Each step forms the 2n x 2n stage system
    (unknowns interleaved by node, half bandwidth 3) and its right-hand side, solves it
    by banded Gaussian elimination with partial pivoting (the algorithm of LAPACK
    ``gbtf2`` / ``gbtrs``) and updates ``(q, v)``.
:func:`instants`
    ``(l, 2 ldot, k0..k3, tip damping)`` at instants from the deployment polynomial (the
    arithmetic of :meth:`tetherdyn.model.Tether.state_nondim` and ``_weights``).
:func:`alpha_step`
    One generalized-alpha step (Newmark and the explicit central scheme are the case
    ``am = af = 0``): right-hand side, tridiagonal solve with partial pivoting (the
    algorithm of LAPACK ``gtsv``), update.
:func:`hermite`
    Cubic Hermite interpolation of the state inside a step.
:func:`error_norm`, :func:`finite_sum`, :func:`slope`
    The driver's per-step reductions: the RMS local error over the scales, the
    non-finite check and the largest tether slope.

A solve that meets an exactly zero pivot reports ``info > 0`` (as LAPACK does); the
caller raises :class:`numpy.linalg.LinAlgError`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["gauss4_attempt", "instants", "alpha_step", "hermite",
           "error_norm", "finite_sum", "slope", "energies"]


@njit(cache=True, nogil=True)
def _combine(coef, basis):
    """``coef @ basis`` (rows, 3 n)."""
    rows, nb = coef.shape
    m = basis.shape[1]
    out = np.zeros((rows, m))
    for r in range(rows):
        for b in range(nb):
            c = coef[r, b]
            if c != 0.0:
                for i in range(m):
                    out[r, i] += c * basis[b, i]
    return out


@njit(cache=True, nogil=True)
def instants(ts, breaks, poly, par):
    """``(l, 2 ldot, k0, k1, k2, k3, d)`` (len(ts), 7) at the instants ``ts`` from the
    deployment polynomial ``breaks``, ``poly`` (3, pieces, deg + 1) and ``par`` ``(Ft,
    mt, tip mass, d)``: the floats of :meth:`tetherdyn.model.Tether.instant_coefficients_nondim`."""
    m = ts.shape[0]
    out = np.empty((m, 7))
    nint = poly.shape[1]
    nc = poly.shape[2]
    Ft = par[0]
    mt = par[1]
    for j in range(m):
        t = ts[j]
        i = np.searchsorted(breaks, t, side="right") - 1
        if i < 0:
            i = 0
        elif i >= nint:
            i = nint - 1
        tau = t - breaks[i]
        y = np.zeros(3)
        for d in range(3):
            acc = 0.0
            for p in range(nc):
                acc = acc * tau + poly[d, i, p]
            y[d] = acc
        ell, ld, ldd = y[0], y[1], y[2]
        out[j, 0] = ell
        out[j, 1] = 2.0 * ld
        out[j, 2] = ldd
        out[j, 3] = -ld * ld / ell
        out[j, 4] = (1.0 - mt * ldd) / ell
        out[j, 5] = -(1.0 / Ft + ldd)
        out[j, 6] = par[3]
    return out


@njit(cache=True, nogil=True)
def _g4_rows(inst, j0, h, gw, tm):
    """``coef`` (8, 6) of the stage rows (:func:`_g4_solve`) from the instants ``j0, j0 + 1`` of
    ``inst`` (the rows of ``Gauss4._weights`` through ``Tether.combine_parts_nondim``);
    ``gw`` the Gauss constants ``(A00, A01, A10, A11, A2_00, A2_01, A2_10, A2_11, c0,
    c1)``."""
    h2 = h * h
    coef = np.empty((8, 6))
    # (stage instant, cm, cg, ck) per row
    js = (0, 0, 1, 1, 0, 0, 1, 1)
    cms = (1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0)
    cgs = (h * gw[0], h * gw[1], h * gw[2], h * gw[3], 0.0, 1.0, 0.0, 1.0)
    cks = (h2 * gw[4], h2 * gw[5], h2 * gw[6], h2 * gw[7], 1.0, h * gw[8], 1.0, h * gw[9])
    for r in range(8):
        w = inst[j0 + js[r]]
        cm = cms[r]
        cg = cgs[r]
        ck = cks[r]
        coef[r, 0] = cm * w[0]
        coef[r, 1] = cg * w[1] + ck * w[2]
        coef[r, 2] = ck * w[3]
        coef[r, 3] = ck * w[4]
        coef[r, 4] = ck * w[5]
        coef[r, 5] = cm * tm + cg * w[6]
    return coef


@njit(cache=True, nogil=True)
def gauss4_attempt(basis, breaks, poly, par, inst, ts, f, q, v, h, gw, b0, b1, adaptive):
    """A whole ``gauss4`` attempt from ``(q, v)`` with step ``h``: returns ``(q1, v1, qm,
    vm, eq, ev, info)``.

    ``ts`` the stage times: 2 (one step) or 6 with ``adaptive`` (the two half steps,
    then the full step, as ``Gauss4.attempt`` takes them); ``f`` (len(ts), k) the tip
    forces there. The per-instant coefficients come from the deployment polynomial
    (:func:`instants`; ``breaks, poly, par`` of
    :meth:`tetherdyn.model.Tether.kernel_parts_nondim`) or, when ``breaks`` is empty,
    are ``inst`` (len(ts), 7) with ``par[2]`` the tip mass. Without ``adaptive`` ``qm,
    vm, eq, ev`` are the new state again. ``info``: 0, or ``> 0`` at the first exactly
    zero pivot (as LAPACK; of the first failing solve).
    """
    if breaks.shape[0] > 0:
        inst = instants(ts, breaks, poly, par)
    tm = par[2]
    if not adaptive:
        bands = _combine(_g4_rows(inst, 0, h, gw, tm), basis)
        q1, v1, info = _g4_solve(bands, f, 0, q, v, h, b0, b1)
        return q1, v1, q1, v1, q1, v1, info
    hh = 0.5 * h
    bands = _combine(_g4_rows(inst, 0, hh, gw, tm), basis)
    qm, vm, info = _g4_solve(bands, f, 0, q, v, hh, b0, b1)
    if info != 0:
        return qm, vm, qm, vm, qm, vm, info
    bands = _combine(_g4_rows(inst, 2, hh, gw, tm), basis)
    q1, v1, info = _g4_solve(bands, f, 2, qm, vm, hh, b0, b1)
    if info != 0:
        return q1, v1, qm, vm, q1, v1, info
    bands = _combine(_g4_rows(inst, 4, h, gw, tm), basis)
    qc, vc, info = _g4_solve(bands, f, 4, q, v, h, b0, b1)
    n, k = q.shape
    eq = np.empty((n, k))
    ev = np.empty((n, k))
    for r in range(n):
        for c in range(k):
            eq[r, c] = (q1[r, c] - qc[r, c]) / 15.0
            ev[r, c] = (v1[r, c] - vc[r, c]) / 15.0
    return q1, v1, qm, vm, eq, ev, info


@njit(cache=True, nogil=True)
def _g4_solve(bands, f, j0, q, v, h, b0, b1):
    """One Gauss collocation step of size ``h`` from formed ``bands`` (8, 3 n); returns
    ``(q1, v1, info)``.

    ``bands`` rows 0-3 the blocks ``(i, j)`` of the stage matrix ``delta_ij M_i + h a_ij
    G_i + h^2 (A^2)_ij K_i`` (row ``2 i + j``), rows 4-7 ``K_0, G_0 + h c_0 K_0, K_1, G_1
    + h c_1 K_1`` of the right-hand side ``-(K_i q + P_i v)``; tip forces ``f[j0], f[j0 +
    1]`` at the two stages; ``q, v`` (n, k); ``b0, b1`` the weights ``(b A)_j`` of the
    displacement update.
    """
    n, k = q.shape
    N = 2 * n
    # LAPACK gbsv storage, transposed: entry (r, c) at ab[c, 6 + r - c] (kl = ku = 3,
    # 3 rows of fill-in above)
    ab = np.zeros((N, 10))
    for i in range(2):
        for j in range(2):
            band = bands[2 * i + j]
            for c in range(n):
                for d in range(3):                   # (r, c) = (c - 1 + d, c), d = 1 + r - c
                    r = c - 1 + d
                    if 0 <= r < n:
                        ab[2 * c + j, 6 + (2 * r + i) - (2 * c + j)] = band[d * n + c]
    # right-hand side -(K_i q + P_i v) + f_i at the aerostat, interleaved
    x = np.zeros((N, k))
    for i in range(2):
        kb = bands[4 + 2 * i]
        pb = bands[5 + 2 * i]
        for r in range(n):
            for col in range(k):
                s = kb[n + r] * q[r, col] + pb[n + r] * v[r, col]
                if r > 0:
                    s += kb[2 * n + r - 1] * q[r - 1, col] + pb[2 * n + r - 1] * v[r - 1, col]
                if r < n - 1:
                    s += kb[r + 1] * q[r + 1, col] + pb[r + 1] * v[r + 1, col]
                x[2 * r + i, col] = -s
    for col in range(k):
        x[N - 2, col] += f[j0, col]
        x[N - 1, col] += f[j0 + 1, col]
    info = _gbsv3(ab, x)
    q1 = np.empty((n, k))
    v1 = np.empty((n, k))
    hh = 0.5 * h
    h2 = h * h
    for r in range(n):
        for col in range(k):
            a1 = x[2 * r, col]
            a2 = x[2 * r + 1, col]
            v1[r, col] = v[r, col] + hh * (a1 + a2)
            q1[r, col] = q[r, col] + h * v[r, col] + (h2 * b0) * a1 + (h2 * b1) * a2
    return q1, v1, info


@njit(cache=True, nogil=True)
def _gbsv3(ab, x):
    """Solve in place the banded system (kl = ku = 3) in gbsv storage ``ab[c, 6 + r - c]``
    for the columns of ``x``: Gaussian elimination with partial pivoting (gbtf2), the
    row interchanges and ``L`` applied to ``x`` as they are made, then ``U`` (6 bands).
    Returns 0, or ``j + 1`` for the first exactly zero pivot ``j``."""
    N = ab.shape[0]
    k = x.shape[1]
    ju = 0
    for j in range(N):
        km = min(3, N - 1 - j)
        p = j
        amax = abs(ab[j, 6])
        for i in range(1, km + 1):
            a = abs(ab[j, 6 + i])
            if a > amax:
                amax = a
                p = j + i
        if amax == 0.0:
            return j + 1
        ju = max(ju, min(p + 3, N - 1))
        if p != j:
            for c in range(j, ju + 1):
                t = ab[c, 6 + p - c]
                ab[c, 6 + p - c] = ab[c, 6 + j - c]
                ab[c, 6 + j - c] = t
            for col in range(k):
                t = x[p, col]
                x[p, col] = x[j, col]
                x[j, col] = t
        piv = 1.0 / ab[j, 6]
        for i in range(1, km + 1):
            ab[j, 6 + i] *= piv
        for c in range(j + 1, ju + 1):
            u = ab[c, 6 + j - c]
            if u != 0.0:
                for i in range(1, km + 1):
                    ab[c, 6 + j + i - c] -= ab[j, 6 + i] * u
        for col in range(k):
            xj = x[j, col]
            if xj != 0.0:
                for i in range(1, km + 1):
                    x[j + i, col] -= ab[j, 6 + i] * xj
    # back substitution with U (diagonal and up to 6 superdiagonals)
    for col in range(k):
        for j in range(N - 1, -1, -1):
            xj = x[j, col] / ab[j, 6]
            x[j, col] = xj
            if xj != 0.0:
                for i in range(max(0, j - 6), j):
                    x[i, col] -= ab[j, 6 + i - j] * xj
    return 0


@njit(cache=True, nogil=True)
def _gtsv(dl, d, du, b):
    """Solve in place the tridiagonal system (sub ``dl``, diagonal ``d``, super ``du``;
    all overwritten) for the columns of ``b``: the algorithm of LAPACK ``dgtsv``
    (partial pivoting, one fill-in superdiagonal). Returns 0 or ``i + 1`` for a zero
    pivot ``i``."""
    n = d.shape[0]
    k = b.shape[1]
    for i in range(n - 1):
        if abs(d[i]) >= abs(dl[i]):
            if d[i] == 0.0:
                return i + 1
            fact = dl[i] / d[i]
            d[i + 1] -= fact * du[i]
            for col in range(k):
                b[i + 1, col] -= fact * b[i, col]
            dl[i] = 0.0
        else:
            fact = d[i] / dl[i]
            d[i] = dl[i]
            temp = d[i + 1]
            d[i + 1] = du[i] - fact * temp
            if i < n - 2:
                dl[i] = du[i + 1]
                du[i + 1] = -fact * dl[i]
            du[i] = temp
            for col in range(k):
                temp = b[i, col]
                b[i, col] = b[i + 1, col]
                b[i + 1, col] = temp - fact * b[i + 1, col]
    if d[n - 1] == 0.0:
        return n
    for col in range(k):
        b[n - 1, col] /= d[n - 1]
        if n > 1:
            b[n - 2, col] = (b[n - 2, col] - du[n - 2] * b[n - 1, col]) / d[n - 2]
        for i in range(n - 3, -1, -1):
            b[i, col] = (b[i, col] - du[i] * b[i + 1, col] - dl[i] * b[i + 2, col]) / d[i]
    return 0


@njit(cache=True, nogil=True)
def _matvec_acc(band, x, s, out):
    """``out += s * A x`` for tridiagonal ``band`` (3 n, flat banded rows) and (n, k) ``x``."""
    n, k = x.shape
    for r in range(n):
        for col in range(k):
            y = band[n + r] * x[r, col]
            if r > 0:
                y += band[2 * n + r - 1] * x[r - 1, col]
            if r < n - 1:
                y += band[r + 1] * x[r + 1, col]
            out[r, col] += s * y


@njit(cache=True, nogil=True)
def alpha_step(coef, basis, f, q, v, a, h, beta, gamma, am, af):
    """One generalized-alpha step; returns ``(q1, v1, a1, info)``.

    ``coef`` rows: 0 ``(1 - am) M + (1 - af) gamma h G + (1 - af) beta h^2 K``, 1 ``G``,
    2 ``K`` and, read only when ``am != 0``, 3 ``M`` (all at ``t + (1 - af) h``); ``f``
    (k,) the tip force there. Newmark's scheme and the central scheme are ``am = af =
    0``, ``gamma = 1/2``.
    """
    n, k = q.shape
    bands = _combine(coef, basis)
    qp = np.empty((n, k))
    vp = np.empty((n, k))
    c1 = (0.5 - beta) * h * h
    c2 = (1.0 - gamma) * h
    for r in range(n):
        for col in range(k):
            qp[r, col] = q[r, col] + h * v[r, col] + c1 * a[r, col]
            vp[r, col] = v[r, col] + c2 * a[r, col]
    rhs = np.zeros((n, k))
    if af != 0.0:
        qa = (1.0 - af) * qp + af * q
        va = (1.0 - af) * vp + af * v
        _matvec_acc(bands[1], va, -1.0, rhs)
        _matvec_acc(bands[2], qa, -1.0, rhs)
    else:
        _matvec_acc(bands[1], vp, -1.0, rhs)
        _matvec_acc(bands[2], qp, -1.0, rhs)
    if am != 0.0:
        _matvec_acc(bands[3], a, -am, rhs)
    for col in range(k):
        rhs[n - 1, col] += f[col]
    m0 = bands[0]
    dl = m0[2 * n:3 * n - 1].copy()
    d = m0[n:2 * n].copy()
    du = m0[1:n].copy()
    info = _gtsv(dl, d, du, rhs)
    q1 = np.empty((n, k))
    v1 = np.empty((n, k))
    cq = beta * h * h
    cv = gamma * h
    for r in range(n):
        for col in range(k):
            q1[r, col] = qp[r, col] + cq * rhs[r, col]
            v1[r, col] = vp[r, col] + cv * rhs[r, col]
    return q1, v1, rhs, info


@njit(cache=True, nogil=True)
def hermite(theta, h, q0, v0, q1, v1, a0, a1, with_a):
    """Cubic Hermite ``q`` and velocity at ``t0 + theta h`` (``with_a``: the velocity
    from the accelerations ``a0, a1``, else the derivative of the cubic)."""
    n, k = q0.shape
    t2 = theta * theta
    t3 = t2 * theta
    h00 = 2 * t3 - 3 * t2 + 1
    h10 = t3 - 2 * t2 + theta
    h01 = 3 * t2 - 2 * t3
    h11 = t3 - t2
    d00 = 6 * t2 - 6 * theta
    d10 = 3 * t2 - 4 * theta + 1
    d01 = 6 * theta - 6 * t2
    d11 = 3 * t2 - 2 * theta
    q = np.empty((n, k))
    v = np.empty((n, k))
    for r in range(n):
        for c in range(k):
            q[r, c] = h00 * q0[r, c] + (h10 * h) * v0[r, c] + h01 * q1[r, c] \
                + (h11 * h) * v1[r, c]
            if with_a:
                v[r, c] = h00 * v0[r, c] + (h10 * h) * a0[r, c] + h01 * v1[r, c] \
                    + (h11 * h) * a1[r, c]
            else:
                v[r, c] = (d00 * q0[r, c] + d01 * q1[r, c]) / h + d10 * v0[r, c] \
                    + d11 * v1[r, c]
    return q, v


@njit(cache=True, nogil=True)
def error_norm(q, q1, eq, v, v1, ev, atol, rtol, with_v):
    """Largest over columns of the RMS of ``eq / scale(q, q1)`` (and of ``ev`` over
    ``scale(v, v1)`` with ``with_v``), ``scale = atol + rtol max(|x0|, |x1|)`` per column."""
    n, k = q.shape
    worst = 0.0
    for c in range(k):
        mq = 0.0
        for r in range(n):
            mq = max(mq, abs(q[r, c]))
        for r in range(n):
            mq = max(mq, abs(q1[r, c]))
        sq = atol + rtol * mq
        acc = 0.0
        for r in range(n):
            e = eq[r, c] / sq
            acc += e * e
        dof = n
        if with_v:
            mv = 0.0
            for r in range(n):
                mv = max(mv, abs(v[r, c]))
            for r in range(n):
                mv = max(mv, abs(v1[r, c]))
            sv = atol + rtol * mv
            for r in range(n):
                e = ev[r, c] / sv
                acc += e * e
            dof = 2 * n
        e = np.sqrt(acc / dof)
        if e != e:                                   # NaN propagates
            return e
        worst = max(worst, e)
    return worst


@njit(cache=True, nogil=True)
def finite_sum(q, v):
    """``sum(q) + sum(v)`` (finite unless the state is)."""
    s = 0.0
    for x in q.flat:
        s += x
    for x in v.flat:
        s += x
    return s


@njit(cache=True, nogil=True)
def slope(q, inv_dz, ell):
    """Largest ``|q_e - q_{e-1}| inv_dz_e / ell`` over elements and columns: (value,
    element, column); the first of equal maxima (as ``argmax``)."""
    n, k = q.shape
    best = -1.0
    be = 0
    bc = 0
    for e in range(n):
        for c in range(k):
            d = q[e, c] - q[e - 1, c] if e > 0 else q[e, c]
            s = abs(d) * inv_dz[e, 0]
            if s > best or (s != s and best == best):
                best = s
                be = e
                bc = c
    return best / ell, be, bc


@njit(cache=True, nogil=True)
def energies(basis, breaks, poly, par, ts, Q, V):
    """Kinetic ``1/2 v^T M v`` and potential ``1/2 q^T K q`` energies (nt, k) of the
    states ``Q, V`` (nt, n, k) at the instants ``ts``, with ``M, K`` formed per instant
    from the constant basis and the deployment polynomial (``breaks, poly, par`` of
    :meth:`tetherdyn.model.Tether.kernel_parts_nondim`; :func:`tetherdyn.fem.energies`
    without the ``(nt, 3, n)`` stacks)."""
    nt, n, k = Q.shape
    inst = instants(ts, breaks, poly, par)
    tm = par[2]
    kin = np.zeros((nt, k))
    pot = np.zeros((nt, k))
    mb = np.empty(3 * n)
    kb = np.empty(3 * n)
    for it in range(nt):
        w = inst[it]
        for i in range(3 * n):
            mb[i] = w[0] * basis[0, i] + tm * basis[5, i]
            kb[i] = (w[2] * basis[1, i] + w[3] * basis[2, i] + w[4] * basis[3, i]
                     + w[5] * basis[4, i])
        for c in range(k):
            sk = 0.0
            sp = 0.0
            for r in range(n):
                ym = mb[n + r] * V[it, r, c]
                yk = kb[n + r] * Q[it, r, c]
                if r > 0:
                    ym += mb[2 * n + r - 1] * V[it, r - 1, c]
                    yk += kb[2 * n + r - 1] * Q[it, r - 1, c]
                if r < n - 1:
                    ym += mb[r + 1] * V[it, r + 1, c]
                    yk += kb[r + 1] * Q[it, r + 1, c]
                sk += V[it, r, c] * ym
                sp += Q[it, r, c] * yk
            kin[it, c] = 0.5 * sk
            pot[it, c] = 0.5 * sp
    return kin, pot
