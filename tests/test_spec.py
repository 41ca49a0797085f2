"""Spec validation: the shipped examples load; every bad input names its key."""

from pathlib import Path

import pytest

from symbolic.spec import SpecError, load_spec, parse_spec

ROOT = Path(__file__).resolve().parents[1]
BASE = '''name = "demo"
dynamics = "single"
agents = 3
state = ["rx", "ry"]
cost = "(rx - i)**2 + ry**2"
[gains]
alpha = 1.0
beta = 2.0
tau = 1.0
[swarm]
radius = 5.0
spacing = 0.5
'''


def spec(text=BASE, **replace):
    for old, new in replace.items():
        text = text.replace(old.replace("__", " = "), new)
    return parse_spec(text)


def test_paper_examples_load():
    s = load_spec(ROOT / "examples/paper_single.toml")
    assert (s.name, s.dynamics, s.N, s.state) == ("paper_single", "single", 6, ("rx", "ry"))
    assert (s.gains.alpha, s.gains.beta, s.gains.tau) == (2.0, 5.0, 1.0)
    assert (s.swarm.R, s.swarm.d, s.swarm.potential.kind) == (5.0, 0.5, "barrier")
    d = load_spec(ROOT / "examples/paper_double.toml")
    assert (d.dynamics, d.gains.alpha, d.gains.beta, d.gains.tau) == ("double", 10.0, 20.0, None)


def test_agent_override():
    p = parse_spec(BASE + '[agent.2]\ncost = "rx**2 + (ry - 1)**2"\n')
    assert p.costs[0] is p.costs[2] and p.costs[1].source == "rx**2 + (ry - 1)**2"


@pytest.mark.parametrize("text, key", [
    (BASE + "colour = 1\n", "colour"),
    (BASE.replace('agents = 3', 'agents = 1'), "agents"),
    (BASE.replace('agents = 3', 'agents = "3"'), "agents"),
    (BASE.replace('agents = 3', 'agents = 3.0'), "agents"),
    (BASE.replace('spacing = 0.5', 'spacing = 5.0'), "swarm.spacing"),
    (BASE.replace('spacing = 0.5', 'spacing = 7.0'), "swarm.spacing"),
    (BASE.replace('radius = 5.0', 'radius = -1.0'), "swarm.radius"),
    (BASE.replace('radius = 5.0', 'radius = 0.0'), "swarm.radius"),
    (BASE + "[simulation]\ndt = 0.0\n", "simulation.dt"),
    (BASE + "[simulation]\ndt = -1e-3\n", "simulation.dt"),
    (BASE + "[simulation]\nt_end = nan\n", "simulation.t_end"),
    (BASE + "[simulation]\nt_end = inf\n", "simulation.t_end"),
    (BASE + "[simulation]\nwobble = 1\n", "simulation.wobble"),
    (BASE + "[simulation]\npositions = [[0.0, 0.0]]\n", "simulation.positions"),
    (BASE + "[simulation]\nvelocities = [[0.0, 0.0],[0.0, 0.0],[0.0, 0.0]]\n", "simulation.velocities"),
    (BASE + "[simulation]\nintegrator = \"rk4\"\n", "simulation.integrator"),
    (BASE.replace('name = "demo"', 'name = "9lives"'), "name"),
    (BASE.replace('name = "demo"', 'name = "my-name"'), "name"),
    (BASE.replace('name = "demo"', 'name = "double"'), "name"),
    (BASE.replace('"rx", "ry"', '"t", "ry"'), "state[0]"),
    (BASE.replace('"rx", "ry"', '"rx", "i"'), "state[1]"),
    (BASE.replace('"rx", "ry"', '"sin", "ry"'), "state[0]"),
    (BASE.replace('"rx", "ry"', '"rx", "rx"'), "state[1]"),
    (BASE.replace('"rx", "ry"', '"rx", "v_rx"'), "state[1]"),
    (BASE.replace('"rx", "ry"', ''), "state"),
    (BASE.replace('dynamics = "single"', 'dynamics = "triple"'), "dynamics"),
    (BASE.replace('beta = 2.0', 'beta = 0.0'), "gains.beta"),
    (BASE.replace('alpha = 1.0', 'alpha = -1.0'), "gains.alpha"),
    (BASE.replace('tau = 1.0\n', ''), "gains.tau"),
    (BASE.replace('dynamics = "single"', 'dynamics = "double"'), "gains.tau"),
    (BASE.replace('cost = "(rx - i)**2 + ry**2"', 'cost = "rx**2 + z"'), "cost"),
    (BASE + '[agent.4]\ncost = "rx**2"\n', "agent.4"),
    (BASE + '[agent.2]\ncost = "__import__(1)"\n', "agent.2.cost"),
    (BASE + '[agent.2]\nfoo = "rx"\n', "agent.2.foo"),
    (BASE.replace('spacing = 0.5', 'spacing = 0.5\npotential = "magic"'), "swarm.potential"),
    (BASE.replace('spacing = 0.5', 'spacing = 0.5\npotential = {initial = "r", other = "x"}'),
     "swarm.potential.other"),
    ("name = \"a\"\nname = \"b\"\n", "invalid TOML"),
    ("this is [ not toml", "invalid TOML"),
])
def test_bad_specs_name_the_key(text, key):
    with pytest.raises(SpecError) as err:
        parse_spec(text)
    assert str(err.value).startswith(key) or key in str(err.value)


def test_missing_file_is_a_spec_error(tmp_path):
    with pytest.raises(SpecError, match="not found"):
        load_spec(tmp_path / "nope.toml")


def test_user_potential_is_parsed():
    p = parse_spec(BASE.replace("spacing = 0.5", 'spacing = 0.5\n[swarm.potential]\n'
                                'initial = "(r - d)**2/(r*(R - r))"\nother = "(r - d)**2/r"'))
    assert p.swarm.potential.kind == "user"
    assert p.swarm.potential.initial.names == {"r", "d", "R"}
