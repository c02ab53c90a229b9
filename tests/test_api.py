"""The public interface as a whole: keyword hygiene of every public function and class.

Replaces the hand-listed "misspelt keyword raises TypeError" tests of the other files:
every public function and class constructor of :mod:`tetherdyn` and of its numerics
modules is checked by introspection, so a new one is covered when it is exported.
"""

from __future__ import annotations

import importlib
import inspect

import pytest

import tetherdyn
from tetherdyn import stability as st
from tetherdyn.errors import InputError

MODULES = ("fem", "model", "integrate", "stability", "qep", "initial", "exact", "planning",
           "charts", "deployment", "system", "rom", "wind", "sweep", "envelope", "results",
           "banded", "atmosphere", "lift", "aerodynamics", "tethermodel", "statics",
           "operating")

UNKNOWN = "definitely_not_an_option"

# Public callables that may take ``**kwargs``, with the reason. Each must validate the
# names itself (checked below).
KWARGS_ALLOWED = {
    # forwards critical_time's keyword-only options and refuses unknown ones
    "tetherdyn.stability.converged_critical_time",
}

# Old (pre-redesign) parameter names that must not appear on the public interface.
BANNED_NAMES = frozenset({"n", "disc", "n_elements", "lumped", "added_mass", "t_span",
                          "t_eval", "dt"})

def _public_callables():
    """``{qualified name: object}`` of every exported function and class (modules,
    constants, exceptions and protocols left out), each object once."""
    seen: dict[int, tuple[str, object]] = {}
    sources = [(tetherdyn, tetherdyn.__all__)]
    for name in MODULES:
        mod = importlib.import_module(f"tetherdyn.{name}")
        assert hasattr(mod, "__all__"), f"tetherdyn.{name} has no __all__"
        sources.append((mod, mod.__all__))
    for mod, names in sources:
        for name in names:
            obj = getattr(mod, name)          # an __all__ entry that is missing fails here
            if inspect.ismodule(obj) or not callable(obj):
                continue
            if inspect.isclass(obj) and (issubclass(obj, BaseException)
                                         or getattr(obj, "_is_protocol", False)):
                continue
            home = getattr(obj, "__module__", mod.__name__)
            seen.setdefault(id(obj), (f"{home}.{obj.__qualname__}", obj))
    return dict(seen.values())


PUBLIC = _public_callables()


def test_every_public_callable_refuses_an_unknown_keyword():
    """(a) no ``**kwargs`` outside KWARGS_ALLOWED; (b) an unknown keyword is refused by
    Python's argument binding (a TypeError naming it, so before the body runs)."""
    assert len(PUBLIC) > 100                    # the walk found the interface
    assert "tetherdyn.stability.eigenvalues" in PUBLIC and "tetherdyn.model.Tether" in PUBLIC
    problems = []
    for qualname, obj in sorted(PUBLIC.items()):
        sig = inspect.signature(obj)
        var_kw = [p.name for p in sig.parameters.values() if p.kind is p.VAR_KEYWORD]
        if qualname in KWARGS_ALLOWED:
            if not var_kw:
                problems.append(f"{qualname}: in KWARGS_ALLOWED but takes no **kwargs")
            continue
        if var_kw:
            problems.append(f"{qualname}: takes **{var_kw[0]}")
            continue
        try:
            obj(**{UNKNOWN: 1})
        except TypeError as exc:
            # object's own constructor (a base class without __init__) refuses every
            # argument in its own words
            if UNKNOWN not in str(exc) and "takes no arguments" not in str(exc):
                problems.append(f"{qualname}: TypeError not about the keyword: {exc}")
        except InputError:
            pass
        except Exception as exc:
            problems.append(f"{qualname}: {type(exc).__name__}: {exc}")
        else:
            problems.append(f"{qualname}: accepted {UNKNOWN}=1")
    assert not problems, "\n".join(problems)


def test_converged_critical_time_validates_the_options_it_forwards(monkeypatch):
    """The allow-listed ``**options`` are checked before any critical time is computed."""
    s = tetherdyn.table1()
    tether = tetherdyn.Tether(tetherdyn.constant_rate(s, 30.0, 400.0), 10)
    calls = []
    real = st.critical_time
    monkeypatch.setattr(st, "critical_time", lambda *a, **k: calls.append(k) or real(*a, **k))
    with pytest.raises(InputError, match=f"unknown option.*{UNKNOWN}"):
        st.converged_critical_time(tether, (10, 20, 40), **{UNKNOWN: 1})
    with pytest.raises(InputError, match="unknown option.*lumped"):  # now a Tether input
        st.converged_critical_time(tether, (10, 20, 40), lumped=True)
    assert calls == []
    # every keyword-only option of critical_time is accepted and passed on
    options = {"k": 2, "method": "dense", "samples": 8, "rtol": 1e-9, "fast_path": True}
    assert set(options) == {name for name, p in inspect.signature(real).parameters.items()
                            if p.kind is p.KEYWORD_ONLY}
    study = st.converged_critical_time(tether, (10, 20, 40), **options)
    assert calls == [options] * 3 and study.elements == (10, 20, 40)


def _old_parameter_names():
    return sorted(f"{q}({p})" for q, obj in PUBLIC.items()
                  for p in inspect.signature(obj).parameters if p in BANNED_NAMES)


def test_no_old_parameter_names():
    """(c): no public parameter named n, disc, n_elements, lumped, added_mass, t_span,
    t_eval or dt: counts are ``elements``, times and lengths carry their unit."""
    assert _old_parameter_names() == []
