"""The build cache of the property tests: one derivation, assumption report and
compiled controller per (costs, gains, N, R, d, backend).

A controller's C is generated once into a content-addressed folder
(:func:`codegen.compiled.generated_sources`) and compiled with the simulation harness
(`verify.sim.harness.build_harness`, which links sim.c in); the C API of the same
library is bound as a :class:`codegen.compiled.CompiledController` (``Controller.api``),
so the closed loop and the differential tests call one compiled copy.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import threading
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import sympy as sp

from codegen.compiled import CompiledController, generated_sources
from symbolic import guard
from symbolic.assumptions import AssumptionReport, check_assumptions
from symbolic.derive import Derivation, derive
from symbolic.spec import Problem
from verify.sim.harness.build import build_harness
from verify.sim.harness.loader import Harness, law_defines, load_harness
from verify.sim.pipeline import require_pair_spacing


def controller_key(problem: Problem, backend: str = "sympy") -> str:
    """What the generated C depends on: costs, gains, N, state, R, d (d_ij), potential."""
    pot = problem.swarm.potential
    doc = {
        "name": problem.name, "dynamics": problem.dynamics, "N": problem.N,
        "state": list(problem.state), "costs": [c.source for c in problem.costs],
        "gains": [problem.gains.alpha, problem.gains.beta, problem.gains.tau],
        "R": problem.swarm.R, "d": problem.swarm.d,
        "potential": [pot.kind, pot.initial.source if pot.initial else None,
                      pot.other.source if pot.other else None],
        "backend": backend,
    }
    doc.update(_law_doc(problem))
    doc.update(_pairs_doc(problem))
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()


def _law_doc(problem: Problem) -> dict:
    """The law (symbolic.law), only when it is not the paper's: default keys unchanged."""
    law = problem.law
    return {} if law.is_default else {"law": [list(law.blocks), law.epsilon, law.gamma]}


def _pairs_doc(problem: Problem) -> dict:
    """Per-pair spacings d_ij (a ``[swarm]`` table or formation), only when there are
    any: the keys of scalar-spacing problems are unchanged."""
    pairs = problem.swarm.pairs
    return {} if pairs is None else {"d_ij": [list(row) for row in pairs]}


def _terms_key(problem: Problem) -> str:
    """What the derivation depends on (not α, β)."""
    pot = problem.swarm.potential
    doc = {"dynamics": problem.dynamics, "N": problem.N, "state": list(problem.state),
           "costs": [c.source for c in problem.costs], "tau": problem.gains.tau,
           "R": problem.swarm.R, "d": problem.swarm.d,
           "potential": [pot.kind, pot.initial.source if pot.initial else None,
                         pot.other.source if pot.other else None]}
    doc.update(_law_doc(problem))
    doc.update(_pairs_doc(problem))
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()


def class_form(der: Derivation):
    """(σ, (g_1, ..., g_N)) if every H_i is the same constant σI, σ > 0, so that
    ∇f_i = σx + g_i(t) (the theorems' premise and Eq. xvoptimal); else (None, None).

    The same decision as `check_assumptions`' "affine-gradient"/"shared-sigma"
    verdicts for Hessians whose entries are free of x and t as derived; g_i is
    ∇f_i − σx expanded (check_assumptions simplifies it, which dominates its run time
    and is not needed here).  A Hessian that depends on x or t only until it is
    simplified is treated as outside the class (the centre property then does not
    apply: conservative), and so is one whose simplification overran its guard
    (:mod:`symbolic.guard`)."""
    xs = der.symbols.x
    dep = set(xs) | {der.symbols.t}
    m = len(xs)
    sigma = None
    for a in der.agents:
        H = a.hessian
        if any(e.free_symbols & dep for e in H):
            return None, None
        try:
            Hn = np.array([[float(H[r, c]) for c in range(m)] for r in range(m)])
        except TypeError:
            return None, None
        s0 = Hn[0, 0]
        if not np.array_equal(Hn, s0 * np.eye(m)) or s0 <= 0:
            return None, None
        cand = guard.nsimplify(H[0, 0], fallback=H[0, 0])
        if sigma is None:
            sigma = cand
        elif guard.simplify(cand - sigma, fallback=None) != 0:
            return None, None            # not shown equal (or not decided): outside the class
    xv = der.symbols.xvec
    # an entry left unexpanded (guard overran) may still show x: outside the class
    g = tuple(sp.ImmutableMatrix(guard.expand(sp.ImmutableMatrix(a.grad - sigma * xv),
                                              fallback=sp.ImmutableMatrix(a.grad - sigma * xv)))
              for a in der.agents)
    if any(e.free_symbols & set(xs) for gi in g for e in gi):
        return None, None
    return sigma, g


@dataclass(frozen=True, eq=False)
class Controller:
    """One generated controller compiled into the simulation harness; ``api`` is its C
    API (NAME_grad, ..., NAME_control) bound in that same library."""

    key: str
    problem: Problem          # the first problem built with this key
    derivation: Derivation
    lib: Harness
    gen_dir: Path
    backend: str
    api: CompiledController


class BuildCache:
    """Generated C and compiled harness libraries, content addressed under ``root``.

    ``root`` defaults to ``$TVSWARM_BUILD_CACHE`` or a fresh temporary directory.
    The generated files of a controller go to ``root/src/NAME-BACKEND-DIGEST`` (named
    by a hash of their bytes, so `build_harness`'s source-hash cache is hit),
    libraries to ``root/build``.  Derivations, assumption reports and loaded
    libraries are memoised in-process."""

    def __init__(self, root: str | Path | None = None):
        env = os.environ.get("TVSWARM_BUILD_CACHE")
        if root is None:
            root = env or tempfile.mkdtemp(prefix="tvswarm-props-")
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)
        self._lock = threading.RLock()
        self._derivations: dict[str, Derivation] = {}
        self._assumptions: dict[tuple, AssumptionReport] = {}
        self._controllers: dict[str, Controller] = {}
        self.builds = 0          # controllers compiled (or found on disk) by this cache

    def derivation(self, problem: Problem) -> Derivation:
        key = _terms_key(problem)
        with self._lock:
            der = self._derivations.get(key)
            if der is None:
                der = self._derivations[key] = derive(problem)
        return der if der.problem is problem else replace(der, problem=problem)

    def assumptions(self, problem: Problem, full: bool = False) -> AssumptionReport:
        """σ and g_i(t) when ∇f_i = σx + g_i(t) (:func:`class_form`), as an
        `AssumptionReport` without verdicts; ``full=True`` runs `check_assumptions`
        (every verdict, on this problem's region and horizon).  Memoised."""
        key = (_terms_key(problem), problem.simulation.t_end, problem.checks.x_box, full)
        with self._lock:
            rep = self._assumptions.get(key)
            if rep is None:
                der = self.derivation(problem)
                if full:
                    rep = check_assumptions(der)
                else:
                    sigma, g = class_form(der)
                    rep = AssumptionReport((), sigma, g, {})
                self._assumptions[key] = rep
        return rep

    def controller(self, problem: Problem, backend: str = "sympy") -> Controller:
        key = controller_key(problem, backend)
        with self._lock:
            ctrl = self._controllers.get(key)
            if ctrl is not None:
                return ctrl
            der = self.derivation(problem)
            src = generated_sources(der, backend, self.root)
            so = build_harness(src.folder, problem.name, self.root / "build",
                               defines=law_defines(problem))
            lib = load_harness(so, problem.name)
            require_pair_spacing(lib, problem)     # per-pair d_ij need run-time params
            api = CompiledController.from_library(lib.lib, problem, backend)
            ctrl = self._controllers[key] = Controller(key, problem, der, lib, src.folder,
                                                       backend, api)
            self.builds += 1
            return ctrl


_DEFAULT: BuildCache | None = None


def default_cache() -> BuildCache:
    """The process-wide cache (shared by the strategies, the tests and `tvswarm fuzz`)."""
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = BuildCache()
    return _DEFAULT
