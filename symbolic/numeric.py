"""The controller terms as NumPy functions, and the call interface they share with the
compiled C (:class:`codegen.compiled.CompiledController`).

    from symbolic.numeric import NumericTerms
    terms = NumericTerms.of(derivation)          # memoised per Derivation object
    terms.phi(1, 0.5, [0.1, 0.2], [0.0, 0.0])    # -> array of shape (m,)

:class:`ControllerTerms` is the interface, in the spirit of CasADi's ``Function`` and
``external``: the symbolic terms evaluated numerically and the generated C answer the
same calls, so a differential test is one loop over implementations.  Its methods
mirror the C API of the generated header (agent index i 1-based, as in the paper):

* ``grad(i, t, x)``                  ∇f_i(x, t), shape (..., m)
* ``hessian(i, t, x)``               H_i(x, t), shape (..., m, m)
* ``phi(i, t, x, v)``                φ_i (after Eq. usingleswarm / Eq. uswarm); v is
  unused (may be None) for the single integrator
* ``S(i, t, x, v)``                  S_i (double integrator; zeros for the single one,
  as in C)
* ``potential(rel, initial)``        V_ij at r = ‖rel‖, rel = x_i − x_j, shape (...)
* ``potential_grad(rel, initial)``   ∂V_ij/∂x_i, shape (..., m)
* ``control(i, t, x, v, rel_x, rel_v, initial)``  u_i of Eq. (usingleswarm) /
  Eq. (uswarm) from the n neighbour rows rel_x (n, m), rel_v (n, m) and the n flags
  ``initial``; one point.
* ``state_init(i, x)``,
  ``control_law(i, t, x, v, z, rel_x, rel_v, initial, alpha, beta, nb=None)``
  the spec's law (symbolic.law): the law state z_i(0) and (u_i, dz_i/dt), as
  NAME_state_init / NAME_control_law (non-default laws; for the default law z is empty
  and u is ``control_gains``); ``nb`` = the neighbours' agent indices j (1-based, one per
  row; law ``adaptive`` reads β_ij = z[law.beta_offset(m) + j − 1]).  ``control`` and
  ``control_gains`` answer the law with the fixed gains (β in place of every β_ij for
  ``adaptive``; ``extension``: Eq. (uswarm) on the internal velocity, v = z_i).

Arguments are validated where they are called (agent index an integer in 1..N, vectors
of the right length) and raise ``ValueError`` naming the argument.  Values may be
non-finite: both implementations propagate NaN and ±inf rather than raising.  Points
may carry leading batch axes (x of shape (..., m), t broadcastable to x.shape[:-1]),
except for ``control``.  ``view.unchecked`` skips the range check of the agent index
(the C returns NaN outside 1..N; tests of that use it).

:class:`NumericTerms` evaluates the SymPy derivation in double precision: each term is
lambdified to NumPy once, on first use (the LDLᵀ straight-line programs of
:mod:`symbolic.program` step by step), and agents sharing a cost template share the
function.  The 30-digit reference is :func:`symbolic.evaluate.evaluate_agent`.
"""

from __future__ import annotations

import functools
import numbers
import weakref
from typing import Callable

import numpy as np
import sympy as sp

from .derive import Derivation
from .spec import Problem

#: the methods every implementation of :class:`ControllerTerms` answers
METHODS: tuple[str, ...] = ("grad", "hessian", "phi", "S", "potential", "potential_grad",
                            "control", "control_gains")


def sgn(a):
    """Componentwise sign with sgn(0) = 0 and, as in the generated C, sgn(NaN) = 0."""
    a = np.asarray(a, dtype=float)
    return (a > 0).astype(float) - (a < 0).astype(float)


class ControllerTerms:
    """The call interface of a controller's terms (module docstring): validation and
    batching here, evaluation in the subclass's ``_agent``, ``_potential``,
    ``_potential_grad`` (each on one validated point or batch)."""

    problem: Problem
    check_index: bool = True

    # -- set by subclasses -------------------------------------------------------
    def _agent(self, kind: str, i: int, t: np.ndarray, x: np.ndarray,
               v: np.ndarray | None) -> np.ndarray:
        raise NotImplementedError

    def _potential(self, rel: np.ndarray, initial: bool) -> np.ndarray:
        raise NotImplementedError

    def _potential_grad(self, rel: np.ndarray, initial: bool) -> np.ndarray:
        raise NotImplementedError

    # -- shape of the problem ----------------------------------------------------
    @property
    def N(self) -> int:
        return self.problem.N

    @property
    def m(self) -> int:
        return self.problem.m

    @property
    def dynamics(self) -> str:
        return self.problem.kernel_dynamics

    @property
    def unchecked(self) -> "ControllerTerms":
        """The same object with the agent index passed through unchecked (it must still
        be an integer); outside 1..N the C API answers NaN."""
        view = object.__new__(type(self))
        view.__dict__.update(self.__dict__)
        view.check_index = False
        return view

    # -- validation --------------------------------------------------------------
    def _index(self, i) -> int:
        if isinstance(i, bool) or not isinstance(i, numbers.Integral):
            raise ValueError(f"i: the agent index must be an integer, got {i!r}")
        i = int(i)
        if self.check_index and not 1 <= i <= self.N:
            raise ValueError(f"i: the agent index must be in 1..{self.N} (1-based, as in "
                             f"the paper), got {i}")
        if not -2 ** 31 <= i < 2 ** 31:
            raise ValueError(f"i: {i} does not fit a C int")
        return i

    def _vector(self, name: str, a, allow_none: bool = False) -> np.ndarray | None:
        if a is None:
            if allow_none:
                return None
            raise ValueError(f"{name}: required for the {self.dynamics} integrator")
        arr = np.asarray(a, dtype=float)
        if arr.ndim == 0 or arr.shape[-1] != self.m:
            raise ValueError(f"{name}: expected shape (..., {self.m}) "
                             f"({', '.join(self.problem.state)}), got {np.shape(a)}")
        return arr

    def _point(self, t, x, v=None, use_v: bool = False):
        x = self._vector("x", x)
        if use_v:
            v = self._vector("v", v, allow_none=self.dynamics == "single")
        t = np.asarray(t, dtype=float)
        try:
            batch = np.broadcast_shapes(x.shape[:-1], t.shape,
                                        () if v is None else v.shape[:-1])
        except ValueError:
            raise ValueError(f"t, x, v: batch shapes {t.shape}, {x.shape[:-1]}"
                             f"{'' if v is None else ', ' + str(v.shape[:-1])} do not "
                             f"broadcast") from None
        x = np.broadcast_to(x, (*batch, self.m))
        t = np.broadcast_to(t, batch)
        if v is not None:
            v = np.broadcast_to(v, (*batch, self.m))
        return t, x, v

    @staticmethod
    def _flag(name: str, initial) -> bool:
        if isinstance(initial, (bool, np.bool_)) or (
                isinstance(initial, numbers.Integral) and int(initial) in (0, 1)):
            return bool(initial)
        raise ValueError(f"{name}: expected a bool (pair were neighbours at t = 0), "
                         f"got {initial!r}")

    # -- the API -----------------------------------------------------------------
    def grad(self, i, t, x) -> np.ndarray:
        """∇f_i(x, t), shape (..., m)."""
        i = self._index(i)
        t, x, _ = self._point(t, x)
        return self._agent("grad", i, t, x, None)

    def hessian(self, i, t, x) -> np.ndarray:
        """H_i(x, t), shape (..., m, m)."""
        i = self._index(i)
        t, x, _ = self._point(t, x)
        return self._agent("hessian", i, t, x, None)

    def phi(self, i, t, x, v=None) -> np.ndarray:
        """φ_i of Eq. (usingleswarm) / Eq. (uswarm), shape (..., m)."""
        i = self._index(i)
        t, x, v = self._point(t, x, v, use_v=True)
        return self._agent("phi", i, t, x, v)

    def S(self, i, t, x, v=None) -> np.ndarray:
        """S_i (proof of Theorem theoremswarmdouble); zeros for the single integrator."""
        i = self._index(i)
        t, x, v = self._point(t, x, v, use_v=True)
        return self._agent("S", i, t, x, v)

    def drive(self, i, t, x, v) -> np.ndarray:
        """q_i = (dH_i/dt) v + ∂_t(d∇f_i/dt) + 2 d∇f_i/dt + ∇f_i (the derivation's
        ``newton_drive``: the double integrator's estimator signal)."""
        i = self._index(i)
        t, x, v = self._point(t, x, v, use_v=True)
        return self._agent("drive", i, t, x, v)

    def potential(self, rel, initial):
        """V_ij at r = ‖rel‖ (a float for one point, else shape (...))."""
        rel = self._vector("rel", rel)
        out = self._potential(rel, self._flag("initial", initial))
        return float(out) if np.ndim(out) == 0 else out

    def potential_grad(self, rel, initial) -> np.ndarray:
        """∂V_ij/∂x_i = V'(r) rel / r, shape (..., m)."""
        rel = self._vector("rel", rel)
        return self._potential_grad(rel, self._flag("initial", initial))

    def _neighbours(self, rel_x, rel_v, initial):
        initial = () if initial is None else initial
        n = len(initial)
        flags = [self._flag(f"initial[{k}]", b) for k, b in enumerate(initial)]

        def rows(name, a, allow_none):
            if a is None or (n == 0 and np.size(a) == 0):
                if n == 0 or allow_none:
                    return None
                raise ValueError(f"{name}: {n} rows required (initial has {n} entries)")
            arr = np.asarray(a, dtype=float).reshape(-1, self.m) if np.size(a) else \
                np.zeros((0, self.m))
            if np.shape(a)[-1:] != (self.m,) or arr.shape[0] != n:
                raise ValueError(f"{name}: expected shape ({n}, {self.m}) (one row per "
                                 f"entry of initial), got {np.shape(a)}")
            return np.ascontiguousarray(arr)

        rx = rows("rel_x", rel_x, False)
        rv = rows("rel_v", rel_v, self.dynamics == "single")
        return n, rx, rv, flags

    def control(self, i, t, x, v, rel_x, rel_v, initial, nb=None) -> np.ndarray:
        """u_i of Eq. (usingleswarm) (single: v and rel_v unused, may be None) or
        Eq. (uswarm), for the neighbours given as rows (n = len(initial), n = 0 with
        None or empty rows); shape (m,).  ``nb``: the neighbours' agent indices (n
        integers in 1..N, none equal to i), which select each pair's spacing d_ij of a
        per-pair ``[swarm] spacing`` table; None: every pair at the uniform d."""
        i = self._index(i)
        x = self._vector("x", x)
        v = self._vector("v", v, allow_none=self.dynamics == "single")
        if x.ndim != 1 or (v is not None and v.ndim != 1) or np.ndim(t) != 0:
            raise ValueError("control: one point (t a number, x and v of shape "
                             f"({self.m},)), got shapes {np.shape(t)}, {x.shape}, "
                             f"{None if v is None else v.shape}")
        n, rx, rv, flags = self._neighbours(rel_x, rel_v, initial)
        ids = self._pair_ids(i, nb, n)
        return self._control(i, float(t), x, v, n, rx, rv, flags, nb=ids)

    def control_gains(self, i, t, x, v, rel_x, rel_v, initial, alpha, beta,
                      nb=None) -> np.ndarray:
        """:meth:`control` with the gains α, β given at run time (NAME_control_gains;
        τ is folded into φ_i); ``nb`` as in :meth:`control`."""
        gains = []
        for name, val in (("alpha", alpha), ("beta", beta)):
            if isinstance(val, bool) or not isinstance(val, (int, float, np.floating, np.integer)):
                raise ValueError(f"{name}: expected a number, got {val!r}")
            gains.append(float(val))
        i = self._index(i)
        x = self._vector("x", x)
        v = self._vector("v", v, allow_none=self.dynamics == "single")
        if x.ndim != 1 or (v is not None and v.ndim != 1) or np.ndim(t) != 0:
            raise ValueError("control_gains: one point (t a number, x and v of shape "
                             f"({self.m},)), got shapes {np.shape(t)}, {x.shape}, "
                             f"{None if v is None else v.shape}")
        n, rx, rv, flags = self._neighbours(rel_x, rel_v, initial)
        ids = self._pair_ids(i, nb, n)
        return self._control(i, float(t), x, v, n, rx, rv, flags, gains=tuple(gains), nb=ids)

    def _pair_ids(self, i: int, nb, n: int) -> list[int] | None:
        """``nb`` of :meth:`control`, validated: n agent indices in 1..N other than i
        (None stays None); an error names the entry."""
        ids = self._neighbour_ids(nb, n)
        if ids is None:
            return None
        for k, j in enumerate(ids):
            if not 1 <= j <= self.N or j == i:
                raise ValueError(f"nb[{k}]: expected an agent index in 1..{self.N} other "
                                 f"than i = {i}, got {j}")
        if not self.problem.swarm.uniform and not self._per_pair_spacing:
            raise ValueError(f"nb: {type(self).__name__} evaluates V_ij at one spacing d "
                             f"(= {self.problem.swarm.d:g}); this spec's per-pair spacing "
                             f"table needs a per-pair evaluation (CompiledController with "
                             f"run-time constants, or verify.sim.pair_terms.PairTerms)")
        return ids

    #: this object evaluates V_ij at each pair's own d_ij given the neighbours' ids
    _per_pair_spacing = False

    def _control(self, i, t, x, v, n, rx, rv, flags, gains=None, edge=None,
                 nb=None) -> np.ndarray:
        """Eq. (usingleswarm) / Eq. (uswarm) assembled from this object's terms, with the
        spec's gains or ``gains`` = (α, β), under the spec's law (symbolic.law):
        sign placement, smoothing and Hessian weighting.  ``edge`` (n,): per-edge gains
        β_ij of law adaptive, in place of β in the k-th sign term (as the C: σ =
        Σ_k β_ik sgn(a_k), assembled with β = 1)."""
        g = self.problem.gains
        law = self.problem.law
        prog = law.program(self.problem.dynamics)
        alpha, beta = (g.alpha, g.beta) if gains is None else gains
        phi = self._agent("phi", i, np.asarray(t), x, v)
        f = _program_fns(law, self.problem.dynamics)
        s = np.zeros(self.m)
        grads = ([rx[k] for k in range(n)] if prog.sums == "rel_x" else
                 [self._potential_grad(rx[k], flags[k]) for k in range(n)])
        for gk in grads:
            s = s + gk
        eb = np.ones(n) if edge is None else np.asarray(edge, dtype=float)
        if edge is not None:
            beta = 1.0                  # the gains are inside the sign terms (LawProgram)
        with np.errstate(all="ignore"):
            if prog.sign_site == "sum":
                sig = f.sum_term(s)
            else:
                args = grads if prog.edge_arg == "grad" else [rv[k] for k in range(n)]
                sig = np.zeros(self.m)
                for k, a in enumerate(args):
                    sig = sig + f.edge_term(np.asarray(a, dtype=float), eb[k])
            w = rv.sum(axis=0) if n and prog.kernel == "double" else np.zeros(self.m)
            swarm = f.swarm(s, w, sig, alpha, beta)
            if prog.weighted:   # u_i = phi_i + A_i^{-1} (swarm terms)
                A = self._agent("hessian", i, np.asarray(t), x, None)
                swarm = np.linalg.solve(A, swarm)
            return swarm + phi

    def state_init(self, i, x) -> np.ndarray:
        """z_i(0) of the law (NAME_state_init): extension 0 (internal velocity), adaptive
        β_ij(0) = gains.beta for j = 1..N; shape (law.state_dim(m, N),)."""
        i = self._index(i)
        prog = self.problem.law.program(self.problem.dynamics)
        z = np.zeros(prog.state_dim(self.m, self.N))
        from symbolic.law.program import BETA
        for slot in prog.state:        # each slot's initial value (LawProgram.state)
            off = prog.offset(slot.name, self.m, self.N)
            z[off:off + slot.doubles(self.m, self.N)] = float(slot.init.subs(BETA, self.problem.gains.beta))
        return z

    def _neighbour_ids(self, nb, n: int) -> list[int] | None:
        """``nb`` as n agent indices (None stays None: the C reads NaN gains then)."""
        if nb is None:
            return None
        arr = np.asarray(nb).reshape(-1)
        ids = []
        for k, j in enumerate(arr.tolist()):
            if isinstance(j, bool) or not float(j).is_integer():
                raise ValueError(f"nb[{k}]: expected an integer agent index, got {j!r}")
            ids.append(int(j))
        if len(ids) != n:
            raise ValueError(f"nb: expected {n} agent indices (one per row), got {len(ids)}")
        return ids

    def _law_state(self, z) -> np.ndarray:
        zdim = self.problem.law.program(self.problem.dynamics).state_dim(self.m, self.N)
        z = np.zeros(0) if z is None else np.asarray(z, dtype=float).reshape(-1)
        if z.shape != (zdim,):
            raise ValueError(f"z: expected shape ({zdim},) (the law state), got {z.shape}")
        return z

    def estimate(self, i, t, x, z, v=None) -> np.ndarray:
        """ŷ_i of law estimator (NAME_estimate): the law state ζ_i plus the agent's own
        signals r_i (:meth:`signals`), shape (Estimator.dim(m),); ``v`` the velocity
        (double integrator)."""
        z = self._law_state(z)
        return z + self.signals(i, float(t), x, z, v)

    def signals(self, i, t, x, z, v=None) -> np.ndarray:
        """Agent i's own signals r_i of law estimator (symbolic.law.program.Estimator), in
        the layout of ŷ_i: x_i (the centre's, with ``Estimator.centre``), the upper
        triangle of H_i and p_i = −H_i φ_i (single) or q_i (``newton_drive``, double) at
        c_i = x_i + ζ^c_i (centre) or x_i.  Points may carry leading batch axes (x, z, v
        of shape (..., m) / (..., q), t broadcastable), as the other terms."""
        est = self.problem.law.program(self.problem.dynamics).estimator
        if est is None:
            raise ValueError(f"estimate: law {self.problem.law.label!r} has no estimator")
        i = self._index(i)
        x = self._vector("x", x)
        z = np.asarray(z, dtype=float)
        m = self.m
        t = np.broadcast_to(np.asarray(t, dtype=float), x.shape[:-1])
        c = x + z[..., :m] if est.centre else x
        H = self._agent("hessian", i, t, c, None)
        if est.velocity:           # double integrator: q_i at (x_i, v_i)
            p = self._agent("drive", i, t, c, self._vector("v", v))
        else:
            p = -np.einsum("...ab,...b->...a", H, self._agent("phi", i, t, c, None))
        h0, p0 = est.offsets(m)
        iu = np.triu_indices(m)
        r = np.zeros(x.shape[:-1] + (est.dim(m),))
        r[..., :h0] = x[..., :h0]
        r[..., h0:p0] = H[..., iu[0], iu[1]]
        r[..., p0:] = p
        return r

    def _estimator_law(self, i, t, x, z, rel_x, initial, est_rows, alpha, beta, v=None,
                       rel_v=None):
        """(u_i, dζ_i/dt) of law estimator: u_i = −α s_i + φ̂_i, φ̂_i = −Ĥ_i⁻¹p̂_i, and
        dζ_i/dt = Σ_j rate(ŷ_i − ŷ_j) (symbolic.law.program.Estimator)."""
        prog = self.problem.law.program(self.problem.dynamics)
        m, est = self.m, prog.estimator
        y = self.estimate(i, t, x, z, v)
        n, rx, rv, flags = self._neighbours(rel_x, rel_v, initial)
        q = est.dim(m)
        rows = np.zeros((0, q)) if n == 0 and est_rows is None else \
            np.asarray(est_rows, dtype=float).reshape(-1, q)
        if rows.shape != (n, q):
            raise ValueError(f"est: expected shape ({n}, {q}) (one estimate per neighbour "
                             f"row), got {np.shape(est_rows)}")
        rate = _estimator_rate(self.problem.law, self.problem.dynamics)
        dz = np.zeros(q)
        for k in range(n):
            dz = dz + rate(y - rows[k], float(beta))
        h0, p0 = est.offsets(m)
        Hh = np.zeros((m, m))
        Hh[np.triu_indices(m)] = y[h0:p0]
        Hh = Hh + np.triu(Hh, 1).T
        with np.errstate(all="ignore"):
            phat = _ldl_solve(Hh, -y[p0:])
        s = np.zeros(m)
        for k in range(n):
            s = s + (rx[k] if prog.sums == "rel_x" else self._potential_grad(rx[k], flags[k]))
        f = _program_fns(self.problem.law, self.problem.dynamics)
        w = rv.sum(axis=0) if est.velocity and n else np.zeros(m)
        swarm = f.swarm(s, w, np.zeros(m), float(alpha), float(beta))
        return swarm + phat, dz

    def control_law(self, i, t, x, v, z, rel_x, rel_v, initial, alpha, beta, nb=None,
                    est=None):
        """(u_i, dz_i/dt) of the spec's law (NAME_control_law), one point; ``nb`` the
        neighbours' agent indices (law adaptive); ``est`` (n, q) the neighbours'
        estimates ŷ_j, one row per neighbour row (law estimator, :meth:`estimate`)."""
        law = self.problem.law
        prog = law.program(self.problem.dynamics)
        zdim = prog.state_dim(self.m, self.N)
        z = self._law_state(z)
        if prog.estimator is not None:
            return self._estimator_law(i, t, x, z, rel_x, initial, est, alpha, beta, v, rel_v)
        ext = prog.internal_velocity
        zo = prog.offset("z", self.m, self.N) if ext else 0     # the internal velocity's slot
        vel = z[zo:zo + self.m] if ext else v
        dz = np.zeros(zdim)
        if not prog.edge_gains:
            out = self.control_gains(i, t, x, vel, rel_x, rel_v, initial, alpha, beta)
        else:
            n, rx, rv, flags = self._neighbours(rel_x, rel_v, initial)
            ids = self._neighbour_ids(nb, n)
            off = prog.offset("beta_edge", self.m, self.N)
            ok = [ids is not None and 1 <= j <= self.N for j in (ids or [0] * n)]
            edge = np.array([z[off + ids[k] - 1] if ok[k] else np.nan for k in range(n)])
            ii = self._index(i)
            xx = self._vector("x", x)
            vv = None if vel is None else self._vector("v", vel)
            out = self._control(ii, float(t), xx, vv, n, rx, rv, flags,
                                gains=(float(alpha), float(beta)), edge=edge)
            rate = _program_fns(law, self.problem.dynamics).edge_rate
            for k in range(n):
                a = rv[k] if prog.edge_arg == "rel_v" else self._potential_grad(rx[k], flags[k])
                if ok[k]:
                    dz[off + ids[k] - 1] = float(rate(float(np.sum(np.abs(a))), law.gamma))
        u = out
        if ext:
            dz[zo:zo + self.m] = out
            u = z[zo:zo + self.m].copy()
        return u, dz


class _ProgramFns:
    """The LawProgram's expressions (symbolic.law.program) lambdified over NumPy arrays
    of the m components, with SGN the law's sign function (:func:`_sign_block`)."""

    def __init__(self, law, dynamics: str):
        from symbolic.law.program import A, ALPHA, BE, BETA, GAMMA, L1, S, SIG, W
        prog = law.program(dynamics)
        mods = [{"sgn": _sign_block(law)}, "numpy"]
        self.sum_term = sp.lambdify((S,), prog.sum_term, mods)
        self.edge_term = sp.lambdify((A, BE), prog.edge_term, mods)
        terms = [sp.lambdify((S, W, SIG, ALPHA, BETA), t, mods) for t in prog.swarm]

        def swarm(*args):        # summed left to right, as the C does
            acc = terms[0](*args)
            for t in terms[1:]:
                acc = acc + t(*args)
            return acc
        self.swarm = swarm
        self.edge_rate = (None if prog.edge_rate is None else
                          sp.lambdify((L1, GAMMA), prog.edge_rate, mods))


@functools.lru_cache(maxsize=64)
def _program_fns(law, dynamics: str) -> _ProgramFns:
    return _ProgramFns(law, dynamics)


@functools.lru_cache(maxsize=64)
def _estimator_rate(law, dynamics: str) -> Callable:
    """The estimator's rate (symbolic.law.program.Estimator.rate) lambdified in (E, β)."""
    from symbolic.law.program import BETA, E
    rate = law.program(dynamics).estimator.rate
    return sp.lambdify((E, BETA), rate, [{"sgn": _sign_block(law)}, "numpy"])


def _ldl_solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A⁻¹ b by the LDLᵀ factorisation without pivoting, in the order the C layer's
    NAME_ldl_factor / NAME_ldl_solve use (a non-positive pivot gives ±inf or NaN, as
    there)."""
    m = len(b)
    F = np.array(A, dtype=float)
    for c in range(m):
        d = F[c, c] - sum(F[c, k] * F[c, k] * F[k, k] for k in range(c))
        F[c, c] = d
        for r in range(c + 1, m):
            e = F[r, c] - sum(F[r, k] * F[c, k] * F[k, k] for k in range(c))
            F[r, c] = e / d
    y = np.array(b, dtype=float)
    for r in range(m):
        for k in range(r):
            y[r] -= F[r, k] * y[k]
    for r in range(m):
        y[r] /= F[r, r]
    for r in range(m - 1, -1, -1):
        for k in range(r + 1, m):
            y[r] -= F[k, r] * y[k]
    return y


@functools.lru_cache(maxsize=64)
def _sign_block(law) -> Callable:
    """sgn, or σ(a/ε) of the law's smoothing block (symbolic.law.blocks, lambdified);
    NaN -> 0 as sgn."""
    block = law.smoothing_block
    if block is None:
        return sgn
    from symbolic.law.blocks import Y
    sigma = sp.lambdify(Y, block.sigma, "numpy")

    def smooth(a):
        q = np.asarray(a, dtype=float) / law.epsilon
        with np.errstate(invalid="ignore"):
            return np.where(np.isnan(q), 0.0, np.broadcast_to(sigma(q), q.shape))
    return smooth


_MEMO: dict[int, "NumericTerms"] = {}


class NumericTerms(ControllerTerms):
    """The SymPy derivation evaluated with NumPy (lambdified once per term, lazily)."""

    def __init__(self, derivation: Derivation):
        if not isinstance(derivation, Derivation):
            raise TypeError(f"derivation: expected a symbolic.derive.Derivation, got "
                            f"{type(derivation).__name__}")
        self.derivation = derivation
        self.problem = derivation.problem
        self._fns: dict = {}
        self._values: dict = {}   # cost parameters other than the spec's (with_params)

    def with_params(self, **values) -> "NumericTerms":
        """The same terms with other values of the cost parameters (``[parameters]``:
        a number, or N numbers for a per-agent one), as
        :meth:`codegen.compiled.CompiledController.with_params`; the gains, tau, R and
        d stay the spec's here (the derivation folds tau, R, d; use
        ``control_gains`` for other alpha, beta)."""
        known = {p.name: p for p in self.problem.parameters}
        for name, val in values.items():
            if name not in known:
                raise ValueError(f"{name}: not a cost parameter of {self.problem.name!r} "
                                 f"(NumericTerms takes the [parameters] only: "
                                 f"{', '.join(known) or 'none'})")
            arr = np.asarray(val, dtype=float).reshape(-1)
            if arr.shape[0] != (self.N if known[name].per_agent else 1):
                raise ValueError(f"{name}: expected {self.N if known[name].per_agent else 1} "
                                 f"values, got {arr.shape[0]}")
        other = object.__new__(type(self))
        other.__dict__.update(self.__dict__)
        other._values = {**self._values, **{k: (list(np.asarray(v, float).reshape(-1))
                                                if known[k].per_agent else float(v))
                                            for k, v in values.items()}}
        return other

    def _param_args(self, i: int) -> list[float]:
        """Agent i's values of the cost parameters (spec order), the trailing lambdify
        arguments."""
        from .derive import parameter_values
        env = parameter_values(self.problem, self.derivation.symbols, i, self._values)
        return [float(env[s]) for s in self.derivation.symbols.params]

    @classmethod
    def of(cls, derivation: Derivation) -> "NumericTerms":
        """The terms of ``derivation``, memoised for as long as that object lives (so
        repeated metrics of one derivation lambdify once)."""
        key = id(derivation)
        terms = _MEMO.get(key)
        if terms is None or terms.derivation is not derivation:
            terms = _MEMO[key] = cls(derivation)
            weakref.finalize(derivation, _MEMO.pop, key, None)
        return terms

    # -- lambdified functions, one per (kind, term object) -------------------------
    def _fn(self, kind: str, obj, build: Callable[[], Callable]) -> Callable:
        key = (kind, id(obj))
        f = self._fns.get(key)
        if f is None:
            f = self._fns[key] = build()
        return f

    def _agent_fn(self, kind: str, i: int) -> Callable:
        a = self.derivation.agent(i)
        sy = self.derivation.symbols
        if kind in ("grad", "hessian"):
            mat = getattr(a, kind)
            return self._fn(kind, mat, lambda: sp.lambdify((*sy.x, sy.t, *sy.params),
                                                           mat.tolist(), "numpy"))
        if kind == "drive":        # the estimator's q_i (newton_drive), in (x, v, t)
            mat = a.newton_drive
            return self._fn(kind, mat, lambda: sp.lambdify((*sy.x, *sy.v, sy.t, *sy.params),
                                                           mat.tolist(), "numpy"))
        prog = a.phi(self.dynamics) if kind == "phi" else a.S
        return self._fn("program", prog, lambda: prog.lambdify((*sy.x, *sy.v, sy.t, *sy.params)))

    def _agent(self, kind, i, t, x, v):
        batch = t.shape
        if not 1 <= i <= self.N:          # unchecked view: as the C API does
            shape = (*batch, self.m, self.m) if kind == "hessian" else (*batch, self.m)
            return np.full(shape, np.nan)
        if kind == "S" and self.dynamics == "single":
            return np.zeros((*batch, self.m))
        f = self._agent_fn(kind, i)
        xs = [x[..., k] for k in range(self.m)]
        ps = self._param_args(i)
        with np.errstate(all="ignore"):
            if kind in ("grad", "hessian"):
                rows = f(*xs, t, *ps)
            else:
                vs = [np.zeros(batch)] * self.m if v is None else [v[..., k] for k in range(self.m)]
                rows = f(*xs, *vs, t, *ps)
        out = np.array([[np.broadcast_to(np.asarray(e, dtype=float), batch) for e in row]
                        for row in rows])            # (m, cols, *batch)
        out = np.moveaxis(out, (0, 1), (-2, -1))     # (*batch, m, cols)
        return out if kind == "hessian" else out[..., 0]

    def _potential_grad(self, rel, initial):
        pt = self.derivation.potential
        f = self._fn(f"dV{int(initial)}", pt,
                     lambda: sp.lambdify(pt.rel, pt.grad(initial).tolist(), "numpy"))
        batch = rel.shape[:-1]
        with np.errstate(all="ignore"):
            rows = f(*[rel[..., k] for k in range(self.m)])
        return np.stack([np.broadcast_to(np.asarray(r[0], dtype=float), batch) for r in rows],
                        axis=-1)

    def _potential(self, rel, initial):
        with np.errstate(all="ignore"):
            r = np.sqrt(np.sum(rel * rel, axis=-1))
        return self.potential_r(r, initial)

    def potential_r(self, r, initial: bool, derivative: int = 0) -> np.ndarray:
        """V(r), V'(r) or V''(r) (``derivative`` 0, 1, 2) of an initial / other pair,
        elementwise on r (the other pairs' V' and V'' are 0 for r >= R)."""
        initial = self._flag("initial", initial)
        if derivative not in (0, 1, 2):
            raise ValueError(f"derivative: must be 0, 1 or 2, got {derivative!r}")
        pt = self.derivation.potential

        def build():
            if derivative == 0:
                expr = pt.value(initial)
            else:
                dv = pt.dV_initial if initial else pt.dV_other
                if derivative == 2:
                    dv = sp.diff(dv, pt.r)
                expr = dv if initial else sp.Piecewise((dv, pt.r < pt.R), (0, True))
            return sp.lambdify(pt.r, _float_constants(expr), "numpy")

        f = self._fn(f"V{derivative}{int(initial)}", pt, build)
        r = np.asarray(r, dtype=float)
        with np.errstate(all="ignore"):
            return np.broadcast_to(np.asarray(f(r), dtype=float), r.shape).copy()


def _float_constants(expr: sp.Expr) -> sp.Expr:
    """Constant subexpressions such as log(10**30) as 30-digit Floats: NumPy cannot
    take the log of an integer beyond 64 bits."""
    return expr.replace(lambda e: e.is_number and not e.is_Atom,
                        lambda e: sp.Float(sp.N(e, 30), 30))
