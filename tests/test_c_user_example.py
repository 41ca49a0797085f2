"""The C example of docs/reference/c-api.md and docs/tutorials/cortex-m4f.md: generate,
`make` the library, compile a user program against it, run it, and compare with a direct
NumPy evaluation of Eq. usingleswarm, including the run-time tuning of beta and tau
(paper_single_params)."""

import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

from verify.cli import main

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("backend", ["sympy", "casadi"])
def test_user_program_builds_and_runs(tmp_path, backend):
    gen = tmp_path / "paper_single"
    assert main(["codegen", str(ROOT / "examples/paper_single.toml"), "-o", str(gen),
                 "--backend", backend]) == 0
    subprocess.run(["make", "-C", str(gen)], check=True, capture_output=True)
    assert (gen / "libpaper_single.a").exists()
    exe = tmp_path / "agent"
    subprocess.run(["cc", "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-O2",
                    f"-I{gen}", str(ROOT / "examples/c_user/agent.c"), f"-L{gen}",
                    "-lpaper_single", "-lm", "-o", str(exe)], check=True, capture_output=True)
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.split("\n")
    u = np.array([float(v) for v in out[0].split()[2:]])
    phi = np.array([float(v) for v in out[1].split()[2:]])
    u_b3 = np.array([float(v) for v in out[2].split()[2:]])
    phi_t2 = np.array([float(v) for v in out[3].split()[2:]])

    # Eq. usingleswarm by hand, agent i = 3, t = 1.5, alpha = 2, beta = 5, tau = 1
    i, t, x = 3, 1.5, np.array([0.2, -1.0])
    g = np.array([2 * (x[0] - i * math.sin(0.2 * t)), 2 * (x[1] - i * math.cos(0.2 * t))])
    gt = np.array([-0.4 * i * math.cos(0.2 * t), 0.4 * i * math.sin(0.2 * t)])
    phi_ref = -(g + gt) / 2
    R, d = 5.0, 0.5

    def dV(rel, initial):
        r = np.linalg.norm(rel)
        if initial:
            v = (r - d) * (R * (r + d) - 2 * d * r) / (r ** 2 * (R - r) ** 2)
        else:
            v = (r - d) * (R - r) ** 2 / r ** 2 if r < R else 0.0
        return v * rel / r

    s = dV(np.array([1.0, 0.5]), True) + dV(np.array([-2.0, 0.3]), False)
    u_ref = -2.0 * s - 5.0 * np.sign(s) + phi_ref
    assert np.allclose(phi, phi_ref, rtol=1e-14, atol=1e-14)
    assert np.allclose(u, u_ref, rtol=1e-13, atol=1e-13)
    # beta changed at run time: u moves by exactly -(3 - 5) sgn(s) (Eq. usingleswarm)
    assert np.all(np.sign(s) != 0)
    assert np.allclose(u_b3 - u, -(3.0 - 5.0) * np.sign(s), rtol=0, atol=1e-13)
    # tau changed at run time: phi = -H^{-1}(tau grad + d grad/dt), H = 2 I
    assert np.allclose(phi_t2, -(2.0 * g + gt) / 2, rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize("backend", ["sympy", "casadi"])
def test_cost_parameters_tuned_at_run_time(tmp_path, backend):
    """examples/c_user/weights/tune_weights.c: agent 3's weight doubled in weighted_params_params
    doubles grad f_3; omega changed moves phi_3 as -H^{-1}(tau grad + d grad/dt) says."""
    gen = tmp_path / "weighted_params"
    assert main(["codegen", str(ROOT / "examples/weighted_params.toml"), "-o", str(gen),
                 "--backend", backend]) == 0
    subprocess.run(["make", "-C", str(gen)], check=True, capture_output=True)
    exe = tmp_path / "tune"
    subprocess.run(["cc", "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-O2",
                    f"-I{gen}", str(ROOT / "examples/c_user/weights/tune_weights.c"), f"-L{gen}",
                    "-lweighted_params", "-lm", "-o", str(exe)], check=True, capture_output=True)
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.split("\n")
    vals = [np.array([float(v) for v in line.split()[-2:]]) for line in out[:4]]
    g, g2, phi, phi3 = vals
    i, t, x, w3 = 3, 1.5, np.array([0.2, -1.0]), 2.0       # the spec's w_3 = 2.0
    for omega, w, want_phi in ((0.2, 2 * w3, phi), (0.3, 2 * w3, phi3)):
        a = i * np.array([math.sin(omega * t), math.cos(omega * t)])
        da = i * omega * np.array([math.cos(omega * t), -math.sin(omega * t)])
        # f = w |x - a(t)|^2: H = 2w I, grad = 2w (x - a), d grad/dt = -2w da, tau = 1
        assert np.allclose(want_phi, -((x - a) - da), rtol=1e-13, atol=1e-13)
    a = i * np.array([math.sin(0.2 * t), math.cos(0.2 * t)])
    assert np.allclose(g, 2 * w3 * (x - a), rtol=1e-14, atol=1e-14)
    assert np.allclose(g2, 2 * g, rtol=1e-15, atol=0)
