"""bench/casadi_plain.py (the peer of bench.generation, issue 15 goal 3) computes the same
φ_i (after Eq. usingleswarm / uswarm), ∇f_i, H_i and S_i as tvswarm's derivation: checked
on random points against the SymPy derivation, for both dynamics and both dense costs."""

import numpy as np
import pytest

from bench import casadi_plain, specs
from symbolic.casadi_terms import sympy_agent_evaluator
from symbolic.derive import derive
from symbolic.spec import parse_spec


@pytest.mark.parametrize("dynamics", ["single", "double"])
@pytest.mark.parametrize("nonquadratic", [False, True])
def test_plain_casadi_script_matches_the_derivation(dynamics, nonquadratic):
    m = 3
    der = derive(parse_spec(specs.dense(m, dynamics=dynamics, nonquadratic=nonquadratic)))
    plain = casadi_plain.kernels(m, dynamics, nonquadratic)
    rng = np.random.default_rng(7)
    for i in (1, 3):
        ref = sympy_agent_evaluator(der, i)
        for _ in range(3):
            t, x, v = float(rng.uniform(-2, 2)), rng.normal(size=m), rng.normal(size=m)
            want = ref(t, x, v)
            for name, fn in plain.items():
                got = np.array(fn(x, v, t, i)).ravel(order="F")
                key = f"phi_{dynamics}" if name == "phi" else name
                exp = np.asarray(want[key], float).ravel()
                assert np.allclose(got, exp, rtol=1e-10, atol=1e-10 * np.abs(exp).max()), name


@pytest.mark.parametrize("dynamics", ["single", "double"])
@pytest.mark.parametrize("nonquadratic", [False, True])
def test_plain_sympy_script_matches_the_derivation(dynamics, nonquadratic, tmp_path):
    """bench/sympy_plain.py (the SymPy peer) derives the same kernels: its programs
    evaluated at random points equal tvswarm's derivation, and the C it writes compiles
    under the strict flags."""
    import subprocess

    import sympy as sp

    from bench import sympy_plain
    from codegen.toolchain import STRICT_CFLAGS, compiler
    m = 3
    der = derive(parse_spec(specs.dense(m, dynamics=dynamics, nonquadratic=nonquadratic)))
    plain = sympy_plain.kernels(m, dynamics, nonquadratic)
    xs, vs, t, i_sym = sympy_plain.symbols(m)
    rng = np.random.default_rng(11)
    for i in (1, 3):
        ref = sympy_agent_evaluator(der, i)
        for _ in range(2):
            tv, x, v = float(rng.uniform(-2, 2)), rng.normal(size=m), rng.normal(size=m)
            env = {t: tv, i_sym: i, **dict(zip(xs, x)), **dict(zip(vs, v))}
            want = ref(tv, x, v)
            for name, (steps, outs) in plain.items():
                vals = dict(env)
                for s, e in steps:
                    vals[s] = sp.Float(e.xreplace(vals), 30)
                got = np.array([float(e.xreplace(vals)) for e in outs])
                key = f"phi_{dynamics}" if name == "phi" else name
                exp = np.asarray(want[key], float).ravel()
                assert np.allclose(got, exp, rtol=1e-10, atol=1e-10 * np.abs(exp).max()), name
    path = sympy_plain.generate(m, tmp_path, dynamics, nonquadratic)
    proc = subprocess.run([*compiler(), *STRICT_CFLAGS, "-c", str(path), "-o",
                           str(tmp_path / "p.o")], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
