"""The models' exact Jacobians (``models/<name>/jacobians.py``, generated from
the compiled dynamics by :mod:`gaitatlas.hybrid.jacobian_codegen`) against
central finite differences of the compiled rhs, events and handlers, in every
mode the model declares, at random states."""

import importlib

import numpy as np
import pytest

from gaitatlas.models import get_model

# one xdist group per model, beside the model's other tests; the head-and-neck
# quadruped's generated Jacobians (8000 lines) take minutes to compile: a heavy
# test, run by `make test-heavy`, not by `make test` (CI's 30 minutes); the
# swing-leg quadruped's (16 modes, 300 kB) alike
HEAVY = ("quadruped_headed", "quadruped_swing")
ALL_MODELS = ("biped", "hopper", "biped_slip", "bouncing_ball", "quadruped_aoa", "quadruped_headed",
              "quadruped_pairs", "quadruped_swing")
MODELS = [pytest.param(name, marks=[pytest.mark.xdist_group(name)]
                       + ([pytest.mark.heavy] if name in HEAVY else []))
          for name in ALL_MODELS]
H = 1e-6
TOL = 1e-7


def _jac_module(name):
    model = get_model(name)
    pkg = model.dynamics.rsplit(".", 1)[0]
    try:
        return model.module, importlib.import_module(pkg + ".jacobians")
    except ImportError:
        pytest.skip(f"model {name} has no jacobians module yet")


def _states(mod, jac, rng, n=4):
    """Random continuous states near standing height, zc near the trunk."""
    names = mod.SPEC.state_names
    for _ in range(n):
        y = 0.3 * rng.standard_normal(mod.N_STATE)
        if "y" in names:
            y[names.index("y")] = 0.85 + 0.1 * rng.random()
        c = y[0] + 0.3 * rng.standard_normal(jac.N_ZC)
        yield y, c


def _fd(fun, w, h=H):
    """Central differences of fun(w) -> vector, columns per w_j."""
    cols = []
    for j in range(w.size):
        wp, wm = w.copy(), w.copy()
        wp[j] += h
        wm[j] -= h
        cols.append((fun(wp) - fun(wm)) / (2 * h))
    return np.array(cols).T


def _close(a, b):
    scale = max(1.0, float(np.max(np.abs(b))))
    assert np.max(np.abs(a - b)) <= TOL * scale, (a, b)


@pytest.mark.parametrize("name", MODELS)
def test_model_jacobians_against_finite_differences(name):
    mod, jac = _jac_module(name)
    rng = np.random.default_rng(7)
    p = mod.SPEC.params()
    n, nw, npar = mod.N_STATE, jac.N_W, jac.N_PARAM
    zc = np.asarray(jac.ZC)
    checked_handlers = 0
    for zs in jac.MODE_SAMPLES:
        for y0, c0 in _states(mod, jac, rng):
            z0 = np.array(zs, float)
            z0[zc] = c0
            w0 = np.concatenate([y0, c0])

            def split(w):
                y = w[:n].copy()
                z = z0.copy()
                z[zc] = w[n:]
                return y, z

            def f_of(w):
                y, z = split(w)
                out = np.zeros(n)
                mod.rhs(0.0, y, z, p, out)
                return out

            def f_of_p(q):
                out = np.zeros(n)
                mod.rhs(0.0, y0, z0, q, out)
                return out

            A = np.zeros((n, nw))
            jac.rhs_jacobian(0.0, y0, z0, p, A)
            _close(A, _fd(f_of, w0))
            B = np.zeros((n, npar))
            jac.rhs_param_jacobian(0.0, y0, z0, p, B)
            _close(B, _fd(f_of_p, p.copy()))

            def g_of(w):
                y, z = split(w)
                g = np.zeros(mod.N_EVENTS)
                mod.events(0.0, y, z, p, g)
                return g

            def g_of_p(q):
                g = np.zeros(mod.N_EVENTS)
                mod.events(0.0, y0, z0, q, g)
                return g

            G = _fd(g_of, w0)
            Gp = _fd(g_of_p, p.copy())
            d = np.zeros(mod.N_EVENTS, np.int64)
            mod.directions(z0, p, d)
            for k in range(mod.N_EVENTS):
                if d[k] == 0:
                    continue
                y, z = y0.copy(), z0.copy()
                if mod.handle(k, 0.0, y, z, p) != 0:
                    continue     # a failure event ends the run: no derivative
                dg = np.zeros(nw)
                jac.event_gradient(k, 0.0, y0, z0, p, dg)
                _close(dg, G[k])
                dgp = np.zeros(npar)
                jac.event_param_gradient(k, 0.0, y0, z0, p, dgp)
                _close(dgp, Gp[k])

                def h_of(w, k=k):
                    y, z = split(w)
                    mod.handle(k, 0.0, y, z, p)
                    return np.concatenate([y, z[zc]])

                def h_of_p(q, k=k):
                    y, z = y0.copy(), z0.copy()
                    mod.handle(k, 0.0, y, z, q)
                    return np.concatenate([y, z[zc]])

                R = np.zeros((nw, nw))
                jac.handle_jacobian(k, 0.0, y0, z0, p, R)
                _close(R, _fd(h_of, w0))
                Rp = np.zeros((nw, npar))
                jac.handle_param_jacobian(k, 0.0, y0, z0, p, Rp)
                _close(Rp, _fd(h_of_p, p.copy()))
                checked_handlers += 1
    assert checked_handlers > 0


@pytest.mark.parametrize("name", MODELS)
def test_tangent_product_is_the_dense_product(name):
    """The generated rhs_jacobian_tangent (M22: straight line over A's
    structural non-zeros, what the variational flow evaluates) gives A·T with
    A from rhs_jacobian (itself checked against finite differences above) in
    every mode, at random states and tangents of several widths; a non-zero
    of A it left out (or a wrong column) shows as an O(1) difference."""
    mod, jac = _jac_module(name)
    rng = np.random.default_rng(11)
    p = mod.SPEC.params()
    n, nw = mod.N_STATE, jac.N_W
    zc = np.asarray(jac.ZC)
    nonzeros = 0
    for zs in jac.MODE_SAMPLES:
        for (y0, c0), m in zip(_states(mod, jac, rng), (1, 3, 5, 12)):
            z0 = np.array(zs, float)
            z0[zc] = c0
            A = np.zeros((n, nw))
            jac.rhs_jacobian(0.0, y0, z0, p, A)
            T = rng.standard_normal((nw, m))
            out = np.full(n * m, np.nan)
            jac.rhs_jacobian_tangent(0.0, y0, z0, p, np.ascontiguousarray(T[:n]).ravel(),
                                     np.ascontiguousarray(T[n:]).ravel(), m, out)
            dense = A @ T
            scale = np.abs(A) @ np.abs(T)
            assert np.all(np.abs(out.reshape(n, m) - dense) <= 1e-13 * scale + 1e-300), \
                (zs, m, out.reshape(n, m) - dense)
            nonzeros += np.count_nonzero(A)
    assert nonzeros > 0


def test_models_declare_their_sensitivity_coordinates():
    """Every registered model has generated Jacobians whose zc are the
    model's CONTINUOUS_DISC, named by the model (Model.continuous_disc)."""
    from gaitatlas.models import get_model

    for name in ALL_MODELS:
        model = get_model(name)
        jac = importlib.import_module(model.jacobians)
        assert tuple(jac.ZC) == model.continuous_disc
        assert jac.N_W == model.module.N_STATE + len(model.continuous_disc)
        assert jac.N_PARAM == len(model.spec.parameters)
    feet = get_model("biped").spec.discrete_names
    assert [feet[i] for i in get_model("biped").continuous_disc] == ["foot_l", "foot_r"]


@pytest.mark.parametrize("name", ["biped", "hopper", "biped_slip", "bouncing_ball", "quadruped_pairs"])
def test_checked_in_jacobians_are_what_the_generator_writes(name, monkeypatch):
    """The generated files are current: the generator, run on today's
    dynamics, writes the checked-in jacobians.py byte for byte (the
    quadrupeds' take minutes of sympy and are left to their FD tests; the leg
    pairs' 15 s)."""
    from pathlib import Path

    gen = importlib.import_module(f"gaitatlas.models.{name}._generate_jacobians")
    written = {}
    monkeypatch.setattr(Path, "write_text", lambda self, text, *a, **k: written.update(
        {self.name: text}))
    gen.main()
    target = Path(gen.__file__).with_name("jacobians.py")
    assert written["jacobians.py"] == target.read_text(encoding="utf-8")
