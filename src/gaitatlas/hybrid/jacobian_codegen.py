"""Generate a model's exact Jacobians from its own compiled functions (sympy).

The model's ``rhs``, ``events`` and ``handle`` are plain Python under their
numba decorators (``py_func``). This module runs those Python functions on
sympy symbols: the continuous state y, the continuous entries zc of the
discrete state (``CONTINUOUS_DISC``: values such as foot positions that the
handlers set from y) and the parameters p are symbols; the rest of z (the
mode: phases, flags) holds concrete representative values, so every branch on
z is taken as in the compiled code. A branch on a symbolic value (a handler
that tests the state, e.g. a graze) is explored both ways and emitted as a
run-time test. sympy then differentiates the traced expressions and prints
numba code, one block per mode. So the derivatives are those of the very code
the engine runs, not of a second transcription of the equations; the tests
check them against finite differences of the compiled functions anyway.

Called by a model's generator script (``models/<name>/_generate_jacobians.py``),
whose output ``jacobians.py`` is checked in; sympy is needed only to
regenerate, never at run time. Names no model.

A model's generator gives:

- ``mode_tests``: for each discrete index that selects the dynamics, a list
  of (representative value, run-time test) pairs; the modes are all
  combinations (e.g. ``{0: [(2.0, "z[0] == 2.0"), (1.0, "z[0] != 2.0")]}``);
- ``base_z``: the representative values of the other discrete entries.

The generated module defines, for the sensitivity coordinates
w = (y, zc) (N_W = N_STATE + N_ZC):

- ``rhs_jacobian(t, y, z, p, A)``: A[i, j] = ∂f_i/∂w_j (N_STATE × N_W);
- ``rhs_jacobian_tangent(t, y, z, p, Ty, Tc, m, out)``: out = A·T for a tangent of
  m columns (flat row-major; docs/models.md M22), straight-line code over A's
  structural non-zeros, which the variational flow evaluates in every stage;
- ``rhs_param_jacobian(t, y, z, p, B)``: ∂f/∂p (N_STATE × N_PARAM);
- ``event_gradient(k, t, y, z, p, dg)``: ∂g_k/∂w (N_W);
- ``event_param_gradient(k, t, y, z, p, dgp)``: ∂g_k/∂p (N_PARAM);
- ``handle_jacobian(k, t, y, z, p, R)``: ∂w⁺/∂w⁻ of event k's handler at
  the pre-event state (N_W × N_W);
- ``handle_param_jacobian(k, t, y, z, p, Rp)``: ∂w⁺/∂p (N_W × N_PARAM);
- ``ZC`` (indices of zc in z), ``N_ZC``, ``N_W``, ``N_PARAM``.

An expression that sympy cannot differentiate into plain arithmetic (a
``min`` over legs in a failure event) is emitted as NaN: a derivative that
uses it is visibly undefined.
"""

from __future__ import annotations

import builtins
import itertools
import math
import types
from typing import Mapping, Sequence

import sympy as sp
from sympy.core.relational import Relational
from sympy.printing.pycode import PythonCodePrinter


# -- tracing ------------------------------------------------------------------------
class _Vec(list):
    """A list standing in for a 1-D array (``.shape`` for code that asks)."""

    @property
    def shape(self):
        return (len(self),)


class _Choices:
    """The branch oracle: each symbolic condition met while tracing consumes
    the next scripted truth value (False beyond the script) and is recorded."""

    def __init__(self, script: Sequence[bool]):
        self.script = list(script)
        self.taken: list[tuple[sp.Basic, bool]] = []

    def __call__(self, rel) -> bool:
        i = len(self.taken)
        truth = self.script[i] if i < len(self.script) else False
        self.taken.append((rel, truth))
        return truth


_ORACLE: list[_Choices] = []


def _rel_bool(self):
    if not _ORACLE:
        raise TypeError(f"cannot decide {self} while tracing")
    return _ORACLE[-1](self)


def _np_shim():
    ns = types.SimpleNamespace()
    for name, fn in (("sqrt", sp.sqrt), ("sin", sp.sin), ("cos", sp.cos), ("tan", sp.tan),
                     ("arctan2", sp.atan2), ("arctan", sp.atan), ("exp", sp.exp),
                     ("log", sp.log), ("abs", sp.Abs), ("floor", sp.floor),
                     ("hypot", lambda a, b: sp.sqrt(a * a + b * b))):
        setattr(ns, name, fn)
    ns.pi = math.pi
    ns.inf = math.inf
    ns.isfinite = lambda v: True
    return ns


def _min(*a):
    vals = a[0] if len(a) == 1 else a
    if all(isinstance(v, (int, float)) for v in vals):
        return builtins.min(vals)
    return sp.Min(*vals)


def _max(*a):
    vals = a[0] if len(a) == 1 else a
    if all(isinstance(v, (int, float)) for v in vals):
        return builtins.max(vals)
    return sp.Max(*vals)


def _traced(fn, cache: dict):
    """A copy of a compiled function's Python source function whose globals
    see sympy in place of numpy, and traced copies of the compiled functions
    it calls."""
    py = getattr(fn, "py_func", fn)
    key = id(py.__globals__)
    if key not in cache:
        g = dict(py.__globals__)
        cache[key] = g
        g["np"] = _np_shim()
        g["min"] = _min
        g["max"] = _max
        g["abs"] = sp.Abs
        g["float"] = lambda v: float(v) if isinstance(v, (int, float)) else v
        for name, value in list(g.items()):
            inner = getattr(value, "py_func", None)
            if inner is not None and callable(inner) and name != "np":
                g[name] = _traced(value, cache)
            elif isinstance(value, types.ModuleType) and value.__name__.startswith("gaitatlas.models"):
                # a shared dynamics module called as ``module.function`` (a
                # model built on a shared physics package): its compiled
                # functions traced too, its constants as they are
                g[name] = _traced_module(value, cache)
    return types.FunctionType(py.__code__, cache[key], py.__name__, py.__defaults__,
                              py.__closure__)


def _traced_module(mod: types.ModuleType, cache: dict) -> types.SimpleNamespace:
    """A stand-in for a model dynamics module another one calls into: each
    compiled function traced (:func:`_traced`), every other name as it is."""
    key = ("module", mod.__name__)
    if key not in cache:
        ns = types.SimpleNamespace()
        cache[key] = ns
        for name, value in vars(mod).items():
            inner = getattr(value, "py_func", None)
            setattr(ns, name, _traced(value, cache) if inner is not None and callable(inner)
                    else value)
    return cache[key]


# -- printing -----------------------------------------------------------------------
class _Printer(PythonCodePrinter):
    def _print_Float(self, expr):
        return repr(float(expr))

    def _print_Rational(self, expr):
        return repr(float(expr))

    def _print_Integer(self, expr):
        return repr(float(expr))

    def _print_Pow(self, expr, rational=False):
        b, e = expr.as_base_exp()
        if e.is_Integer and 1 < int(e) <= 4:
            s = self.parenthesize(b, 100)
            return "(" + "*".join([s] * int(e)) + ")"
        if e.is_Integer and -4 <= int(e) < 0:
            s = self.parenthesize(b, 100)
            return "(1.0/(" + "*".join([s] * (-int(e))) + "))"
        if e == sp.Rational(1, 2):
            return f"math.sqrt({self._print(b)})"
        if e == sp.Rational(-1, 2):
            return f"(1.0/math.sqrt({self._print(b)}))"
        if e == sp.Rational(3, 2):
            return f"({self.parenthesize(b, 100)}*math.sqrt({self._print(b)}))"
        if e == sp.Rational(-3, 2):
            s = self._print(b)
            return f"(1.0/(({s})*math.sqrt({s})))"
        return super()._print_Pow(expr, rational)


_PR = _Printer({"fully_qualified_modules": True, "standard": "python3"})


def _code(expr) -> str:
    if expr.has(sp.Min, sp.Max, sp.Heaviside, sp.Derivative, sp.Subs, sp.sign,
                sp.DiracDelta):
        return "math.nan"
    return _PR.doprint(expr)


def _block(assignments: list[tuple[str, sp.Basic]], indent: str) -> list[str]:
    """Lines assigning each (target, expression), with common subexpressions."""
    nz = [(t, e) for t, e in assignments if e != 0]
    if not nz:
        return [indent + "pass"]
    reps, reduced = sp.cse([e for _, e in nz], symbols=sp.numbered_symbols("c_"))
    lines = [f"{indent}{s} = {_code(v)}" for s, v in reps]
    lines += [f"{indent}{t} = {_code(e)}" for (t, _), e in zip(nz, reduced)]
    return lines


# -- the generator --------------------------------------------------------------------
def generate(module, zc: Sequence[int], mode_tests: Mapping[int, Sequence[tuple[float, str]]],
             base_z: Mapping[int, float] | None = None, header: str = "") -> str:
    """Source of the Jacobian module of the dynamics module ``module``."""
    n, nd, ne = module.N_STATE, module.N_DISC, module.N_EVENTS
    npar = len(module.SPEC.parameters)
    zc = tuple(int(i) for i in zc)
    nw = n + len(zc)
    ys = sp.symbols(f"y_0:{n}", real=True)
    cs = sp.symbols(f"zc_0:{len(zc)}", real=True) if zc else ()
    ps = sp.symbols(f"p_0:{npar}", real=True)
    t = sp.Symbol("t", real=True)
    w = list(ys) + list(cs)
    cache: dict = {}
    rhs = _traced(module.rhs, cache)
    events = _traced(module.events, cache)
    handle = _traced(module.handle, cache)

    idx = sorted(mode_tests)
    modes = []
    for combo in itertools.product(*(mode_tests[i] for i in idx)):
        zv = [0.0] * nd
        for i, v in (base_z or {}).items():
            zv[i] = float(v)
        for i, (v, _) in zip(idx, combo):
            zv[i] = float(v)
        test = " and ".join(f"({c})" for _, c in combo) or "True"
        modes.append((zv, test))

    def zvec(zv):
        z = _Vec(zv)
        for j, i in enumerate(zc):
            z[i] = cs[j]
        return z

    def sym(v):
        return sp.sympify(v)

    saved = Relational.__bool__
    Relational.__bool__ = _rel_bool
    try:
        rhs_blocks, rhsp_blocks, ev_blocks, evp_blocks, h_blocks, hp_blocks = \
            [], [], [], [], [], []
        for zv, test in modes:
            f = _Vec([sp.Integer(0)] * n)
            _ORACLE.append(_Choices([]))
            rhs(t, _Vec(ys), zvec(zv), _Vec(ps), f)
            _ORACLE.pop()
            F = sp.Matrix([sym(v) for v in f])
            A = F.jacobian(w)
            B = F.jacobian(ps)
            rhs_blocks.append((test, [(f"A[{i}, {j}]", A[i, j]) for i in range(n)
                                      for j in range(nw)]))
            rhsp_blocks.append((test, [(f"B[{i}, {j}]", B[i, j]) for i in range(n)
                                       for j in range(npar)]))
            g = _Vec([sp.Integer(0)] * ne)
            _ORACLE.append(_Choices([]))
            events(t, _Vec(ys), zvec(zv), _Vec(ps), g)
            _ORACLE.pop()
            for k in range(ne):
                gk = sym(g[k])
                ev_blocks.append((k, test, [(f"dg[{j}]", sp.diff(gk, v)) for j, v in
                                            enumerate(w)]))
                evp_blocks.append((k, test, [(f"dgp[{j}]", sp.diff(gk, v)) for j, v in
                                             enumerate(ps)]))
            for k in range(ne):
                paths = _handler_paths(handle, k, t, ys, zvec, zv, ps, zc)
                h_paths, hp_paths = [], []
                for conds, yo, zo in paths:
                    out = sp.Matrix([sym(v) for v in yo] + [sym(zo[i]) for i in zc])
                    R = out.jacobian(w)
                    Rp = out.jacobian(ps)
                    h_paths.append((conds, [(f"R[{i}, {j}]", R[i, j] - (1 if i == j else 0))
                                            for i in range(nw) for j in range(nw)]))
                    hp_paths.append((conds, [(f"Rp[{i}, {j}]", Rp[i, j]) for i in range(nw)
                                             for j in range(npar)]))
                h_blocks.append((k, test, h_paths))
                hp_blocks.append((k, test, hp_paths))
    finally:
        Relational.__bool__ = saved
        _ORACLE.clear()

    out = [header.rstrip() + "\n" if header else "",
           "import math\n\nimport numpy as np\n\nfrom gaitatlas.hybrid.model import model_function\n",
           f"N_STATE = {n}", f"N_DISC = {nd}", f"N_EVENTS = {ne}", f"N_PARAM = {npar}",
           f"ZC = np.array({list(zc)!r}, dtype=np.int64)",
           f"N_ZC = {len(zc)}", f"N_W = {nw}",
           "#: one representative discrete state per mode (for tests)",
           f"MODE_SAMPLES = {tuple(tuple(zv) for zv, _ in modes)!r}", ""]
    unpack = ([f"    y_{i} = y[{i}]" for i in range(n)]
              + [f"    zc_{j} = z[{i}]" for j, i in enumerate(zc)]
              + [f"    p_{i} = p[{i}]" for i in range(npar)])

    def emit_modes(name, args, target, blocks, doc):
        lines = ["", "", "@model_function", f"def {name}({args}):", f'    """{doc}"""',
                 f"    {target}[:] = 0.0"]
        body_used = _used(unpack, blocks)
        lines += body_used
        first = True
        groups = _dedupe([(test, _block(asg, "        ")) for test, asg in blocks],
                         len(modes))
        for test, body in groups:
            if body == ["        pass"]:
                continue
            lines.append(f"    {'if' if first else 'elif'} {test}:")
            lines += body
            first = False
        return lines

    def emit_tangent(blocks):
        lines = ["", "", "@model_function", "def rhs_jacobian_tangent(t, y, z, p, Ty, Tc, m, out):",
                 '    """out = A·T (docs/models.md M22): A = ∂f/∂(y, zc) in the mode of z, T the '
                 'tangent\n    (N_W × m) with its N_STATE y rows in ``Ty`` and its N_ZC zc rows in '
                 '``Tc``,\n    ``Ty``, ``Tc`` and ``out`` (N_STATE × m) flat row-major; straight '
                 'line over A\'s\n    structural non-zeros (those of :func:`rhs_jacobian`, the '
                 'same values, summed in\n    column order)."""']
        lines += _used(unpack, blocks)
        groups = _dedupe([(test, _tangent_block(asg, n, "        ")) for test, asg in blocks],
                         len(modes))
        for j, (test, body) in enumerate(groups):
            lines.append(f"    {'if' if j == 0 else 'elif'} {test}:")
            lines += body
        if not (len(groups) == 1 and groups[0][0] == "True"):
            lines += ["    else:", f"        for i in range({n} * m):", "            out[i] = 0.0"]
        return lines

    def emit_events(name, args, target, blocks, doc):
        lines = ["", "", "@model_function", f"def {name}({args}):", f'    """{doc}"""',
                 f"    {target}[:] = 0.0"]
        lines += _used(unpack, [(None, a) for _, _, a in blocks])
        for k in range(ne):
            sub = _dedupe([(test, _block(asg, "            ")) for kk, test, asg in blocks
                           if kk == k], len(modes))
            sub = [(tst, body) for tst, body in sub if body != ["            pass"]]
            if not sub:
                continue
            lines.append(f"    if k == {k}:")
            for j, (test, body) in enumerate(sub):
                lines.append(f"        {'if' if j == 0 else 'elif'} {test}:")
                lines += body
        return lines

    def emit_handles(name, args, target, blocks, doc, identity):
        lines = ["", "", "@model_function", f"def {name}({args}):", f'    """{doc}"""',
                 f"    {target}[:] = 0.0"]
        if identity:
            lines += [f"    for i in range({nw}):", f"        {target}[i, i] = 1.0"]
        allasg = [(None, a) for _, _, paths in blocks for _, a in paths]
        allasg += [(None, [("", c) for c, _ in conds]) for _, _, paths in blocks
                   for conds, _ in paths]
        lines += _used(unpack, allasg)
        for k in range(ne):
            per_mode = []
            for kk, test, paths in blocks:
                if kk != k:
                    continue
                body = []
                for j, (conds, asg) in enumerate(paths):
                    blk = _block([(tg, e) for tg, e in asg],
                                 "                " if conds else "            ")
                    adds = [ln.replace(" = ", " += ", 1) if ln.strip().startswith(target + "[")
                            else ln for ln in blk]
                    if conds:
                        cond = " and ".join(
                            f"({'' if tr else 'not '}({_code(c)}))" for c, tr in conds)
                        body.append(f"            {'if' if j == 0 else 'elif'} {cond}:")
                    body += adds
                per_mode.append((test, body))
            per_mode = _dedupe(per_mode, len(modes))
            per_mode = [(tst, b) for tst, b in per_mode
                        if any(ln.strip() not in ("pass",) and "+=" in ln for ln in b)]
            if not per_mode:
                continue
            lines.append(f"    if k == {k}:")
            for j, (test, body) in enumerate(per_mode):
                lines.append(f"        {'if' if j == 0 else 'elif'} {test}:")
                lines += body
        return lines

    out += emit_modes("rhs_jacobian", "t, y, z, p, A", "A", rhs_blocks,
                      "A = ∂f/∂(y, zc) in the mode of z (N_STATE × N_W).")
    out += emit_tangent(rhs_blocks)
    out += emit_modes("rhs_param_jacobian", "t, y, z, p, B", "B", rhsp_blocks,
                      "B = ∂f/∂p in the mode of z (N_STATE × N_PARAM).")
    out += emit_events("event_gradient", "k, t, y, z, p, dg", "dg", ev_blocks,
                       "dg = ∂g_k/∂(y, zc) in the mode of z (N_W).")
    out += emit_events("event_param_gradient", "k, t, y, z, p, dgp", "dgp", evp_blocks,
                       "dgp = ∂g_k/∂p in the mode of z (N_PARAM).")
    out += emit_handles("handle_jacobian", "k, t, y, z, p, R", "R", h_blocks,
                        "R = ∂(y⁺, zc⁺)/∂(y⁻, zc⁻) of event k's handler at the pre-event "
                        "state (N_W × N_W; identity where the handler leaves w alone).", True)
    # the parameter Jacobian has no identity part: write it without "- identity"
    out += emit_handles("handle_param_jacobian", "k, t, y, z, p, Rp", "Rp", hp_blocks,
                        "Rp = ∂(y⁺, zc⁺)/∂p of event k's handler (N_W × N_PARAM).", False)
    return "\n".join(out) + "\n"


def _tangent_block(assignments: list[tuple[str, sp.Basic]], n: int, indent: str) -> list[str]:
    """The body of ``rhs_jacobian_tangent`` in one mode: the non-zero entries of A
    (``assignments``: ("A[i, j]", expression), row-major, as :func:`_block` gets
    them: the same common subexpressions, so the same values), then one loop
    over the m columns with each row of A·T as one sum over the row's
    non-zeros in column order (a constant ±1 entry adds its tangent entry)."""
    nz = [(t, e) for t, e in assignments if e != 0]
    if not nz:
        return [f"{indent}for i in range({n} * m):", f"{indent}    out[i] = 0.0"]
    reps, reduced = sp.cse([e for _, e in nz], symbols=sp.numbered_symbols("c_"))
    lines = [f"{indent}{s} = {_code(v)}" for s, v in reps]
    rows: dict[int, list[str]] = {i: [] for i in range(n)}
    for (target, _), e in zip(nz, reduced):
        i, j = (int(v) for v in target[2:-1].split(","))
        src = f"Ty[{j} * m + c]" if j < n else f"Tc[{j - n} * m + c]"
        if j < n and j == 0:
            src = "Ty[c]"
        elif j >= n and j == n:
            src = "Tc[c]"
        if e == 1:
            term = src
        elif e == -1:
            term = f"(-{src})"
        else:
            if not (e.is_Symbol or e.is_Number):
                name = f"a_{i}_{j}"
                lines.append(f"{indent}{name} = {_code(e)}")
            else:
                name = _code(e)
            term = f"{name}*{src}"
        rows[i].append(term)
    lines.append(f"{indent}for c in range(m):")
    for i in range(n):
        dst = "out[c]" if i == 0 else f"out[{i} * m + c]"
        lines.append(f"{indent}    {dst} = {' + '.join(rows[i]) if rows[i] else '0.0'}")
    return lines


def _handler_paths(handle, k, t, ys, zvec, zv, ps, zc):
    """All branches of handler k on symbolic state: [(conditions, y⁺, z⁺)]."""
    paths = []
    todo = [[]]
    seen = set()
    while todo:
        script = todo.pop()
        y = _Vec(ys)
        z = zvec(zv)
        ch = _Choices(script)
        _ORACLE.append(ch)
        try:
            handle(k, t, y, z, _Vec(ps))
        finally:
            _ORACLE.pop()
        taken = tuple(tr for _, tr in ch.taken)
        if taken in seen:
            continue
        seen.add(taken)
        paths.append((list(ch.taken), list(y), list(z)))
        for i in range(len(taken)):
            alt = list(taken[:i]) + [not taken[i]]
            if tuple(alt) not in {tuple(s[:i + 1]) for s in seen}:
                todo.append(alt)
    # order: paths with more specific conditions first do not matter — each
    # path's conditions are complete and mutually exclusive
    return paths


def _dedupe(blocks, n_modes=None):
    """Merge blocks with identical bodies (their tests or-ed; "True" for all
    ``n_modes`` modes)."""
    order: list[list[str]] = []
    tests: dict[tuple, list[str]] = {}
    for test, body in blocks:
        key = tuple(body)
        if key not in tests:
            tests[key] = []
            order.append(body)
        tests[key].append(test)
    def test(b):
        ts = tests[tuple(b)]
        if n_modes is not None and len(ts) == n_modes:
            return "True"
        return " or ".join(f"({t})" for t in ts) if len(ts) > 1 else ts[0]

    return [(test(b), b) for b in order]


def _used(unpack, blocks):
    """The unpacking lines (y_i = y[i], ...) of the symbols the blocks use."""
    names = set()
    for _, asg in blocks:
        for _, e in asg:
            if e != 0:
                names |= {s.name for s in e.free_symbols}
    return [ln for ln in unpack if ln.split("=")[0].strip() in names]
