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


# ---------------------------------------------------------------------------
# the writer: parse_spec(dump_spec(p)) == p
# ---------------------------------------------------------------------------

import math  # noqa: E402

from hypothesis import HealthCheck, assume, example, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from hypothesis import reject  # noqa: E402
from symbolic.spacing import SpacingError, formation_spacing  # noqa: E402

from symbolic.spec import (MAX_DERIVE_WORK, dump_spec, problem_from_dict,  # noqa: E402
                           toml_string)

NAMES = ("rx", "ry", "q0", "_z", "Lam")
ANY_FLOAT = st.floats(allow_nan=False, allow_infinity=False)
POSITIVE = st.floats(min_value=5e-324, allow_infinity=False)
EXTREMES = st.sampled_from([1e-300, 0.1, 5e-324, 1.7976931348623157e308, 1e16, 1.0 / 3])
SCALES = st.one_of(st.sampled_from([1e-300, 0.1, 1e300, 1e16, 1.0 / 3]), st.floats(1e-300, 1e300))


def _expr(names):
    """Cost/potential source text: valid expressions in odd but legal spellings
    (tabs, spaces, ``1_000``, exponents, hex) and comments holding quotes,
    backslashes and ``#`` — all of which the writer must escape."""
    atom = st.one_of(st.sampled_from(names),
                     st.sampled_from(["0.1", "1e-3", "2", "1_000", "0x10", "pi", "3.25E+2"]))
    tree = st.recursive(atom, lambda e: st.one_of(
        st.tuples(e, st.sampled_from(["+", "-", "*", "/"]), e).map(
            lambda a: f"({a[0]} {a[1]} {a[2]})"),
        st.tuples(st.sampled_from(["sin", "cos", "exp", "tanh", "abs", "sqrt"]), e).map(
            lambda a: f"{a[0]}({a[1]})"),
        e.map(lambda x: f"-{x}"),
        e.map(lambda x: f"{x}**2")), max_leaves=6)
    pad = st.sampled_from(["", " ", "\t", "  \t "])
    comment = st.sampled_from(["", ' # "quoted"', " # back\\slash \\n \\u0041", " # \t'#'"])
    return st.tuples(pad, tree, pad, comment).map("".join)


@st.composite
def spec_dicts(draw):
    dyn = draw(st.sampled_from(["single", "double"]))
    N = draw(st.integers(2, 5))
    m = draw(st.integers(1, 3))
    state = draw(st.lists(st.sampled_from(NAMES), min_size=m, max_size=m, unique=True))
    cost = _expr(tuple(state) + ("t", "i"))
    data = {"name": draw(st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,20}", fullmatch=True)
                         .filter(lambda s: s not in ("double", "int", "if", "for", "do"))),
            "dynamics": dyn, "agents": N, "state": state, "cost": draw(cost)}
    agents = draw(st.lists(st.integers(1, N), max_size=N, unique=True))
    if agents:
        data["agent"] = {str(k): {"cost": draw(cost)} for k in agents}
    alpha = draw(st.one_of(EXTREMES, POSITIVE, st.just(0.0), st.just(-0.0))
                 if dyn == "single" else st.one_of(EXTREMES, POSITIVE))
    gains = {"alpha": alpha, "beta": draw(st.one_of(EXTREMES, POSITIVE))}
    if dyn == "single":
        gains["tau"] = draw(st.one_of(EXTREMES, POSITIVE))
    data["gains"] = gains
    R = draw(SCALES)
    d = R * draw(st.floats(1e-6, 0.999))
    swarm = {"radius": R, "spacing": d}
    kind = draw(st.sampled_from(["scalar", "table", "formation"]))   # per-pair d_ij
    if kind == "table":
        T = [[0.0] * N for _ in range(N)]
        for a in range(N):
            for b in range(a + 1, N):
                T[a][b] = T[b][a] = R * draw(st.floats(1e-6, 0.999))
        swarm["spacing"] = T
    elif kind == "formation":
        del swarm["spacing"]
        swarm["formation"] = [[R * draw(st.floats(-0.2, 0.2)) for _ in range(m)]
                              for _ in range(N)]
        try:
            formation_spacing(swarm["formation"], N, m, R)
        except SpacingError:
            reject()      # coinciding (or underflowing) positions: the loader's error
    pot = draw(st.sampled_from(["absent", "barrier", "user"]))
    if pot == "barrier":
        swarm["potential"] = "barrier"
    elif pot == "user":
        v = _expr(("r", "d", "R"))
        swarm["potential"] = {"initial": draw(v), "other": draw(v)}
    data["swarm"] = swarm
    sim = {}
    if draw(st.booleans()):
        t_end = draw(SCALES)
        sim["t_end"] = t_end
        sim["dt"] = t_end / draw(st.integers(1, 10 ** 6))
    for key, strat in (("seed", st.integers(0, 2 ** 63 - 1)), ("initial_box", POSITIVE),
                       ("integrator", st.sampled_from(["euler", "implicit-sgn",
                                                       "implicit-sgn-coupled"])),
                       ("record_every", st.integers(0, 10 ** 6))):
        if draw(st.booleans()):
            sim[key] = draw(strat)
    row = st.lists(st.one_of(ANY_FLOAT, EXTREMES, st.just(-0.0)), min_size=m, max_size=m)
    if draw(st.booleans()):
        sim["positions"] = draw(st.lists(row, min_size=N, max_size=N))
    if dyn == "double" and draw(st.booleans()):
        sim["velocities"] = draw(st.lists(row, min_size=N, max_size=N))
    data["simulation"] = sim
    if draw(st.booleans()):
        data["checks"] = {"x_box": draw(st.one_of(EXTREMES, POSITIVE))}
    if sim.get("integrator", "euler") == "euler" and draw(st.booleans()):
        data["law"] = draw(law_tables(dyn, alpha > 0))
    return data


@st.composite
def law_tables(draw, dyn, alpha_positive):
    """A valid [law] table (blocks in any order, epsilon / gamma given or defaulted)."""
    placements = ["paper", "pairwise"] + (["extension"] if alpha_positive else []) \
        if dyn == "single" else ["paper"]
    blocks = [draw(st.sampled_from(placements))] if draw(st.booleans()) else []
    smooth = draw(st.sampled_from([None, "boundary-sat", "boundary-tanh"]))
    blocks += [smooth] if smooth else []
    edge_signs = dyn == "double" or any(b in ("pairwise", "extension") for b in blocks)
    blocks += [b for b in ("adaptive", "weighted") if draw(st.booleans()) and edge_signs]
    blocks = draw(st.permutations(blocks))
    table = {"blocks": list(blocks)}
    if smooth and draw(st.booleans()):
        table["epsilon"] = draw(st.one_of(EXTREMES, POSITIVE))
    if "adaptive" in blocks and draw(st.booleans()):
        table["gamma"] = draw(st.one_of(EXTREMES, POSITIVE))    # 0 never adapts: refused
    return table


def _same_floats(a, b):
    """== plus the sign of zero (-0.0 == 0.0, but the writer must keep the sign)."""
    if isinstance(a, float):
        return a == b and math.copysign(1, a) == math.copysign(1, b)
    if isinstance(a, tuple):
        return len(a) == len(b) and all(_same_floats(x, y) for x, y in zip(a, b))
    return a == b


def assert_round_trip(p):
    text = dump_spec(p)
    q = parse_spec(text)
    assert q == p
    assert dump_spec(q) == text                       # deterministic, a fixed point
    assert text.isascii()
    for a, b in ((p.gains.alpha, q.gains.alpha), (p.simulation.positions, q.simulation.positions),
                 (p.simulation.velocities, q.simulation.velocities)):
        assert _same_floats(a, b)
    return text


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(spec_dicts())
@example({"name": "e", "dynamics": "single", "agents": 2, "state": ["rx"], "cost": "rx**2",
          "gains": {"alpha": -0.0, "beta": 1e-300, "tau": 0.1},
          "swarm": {"radius": 1.7976931348623157e308, "spacing": 5e-324},
          "simulation": {"positions": [[-0.0], [1e-300]], "t_end": 0.1, "dt": 0.1}})
def test_dump_parse_round_trip(data):
    try:
        problem = problem_from_dict(data)
    except SpecError as exc:
        # the drawn tree can divide by a constant zero, (0.1 - 0.1): refused with that
        # reason, which is right; every other refusal of a drawn dict is a failure
        assume("division by zero" not in str(exc))
        raise
    assert_round_trip(problem)


def test_round_trip_of_the_shipped_examples():
    for f in ("paper_single.toml", "paper_double.toml"):
        assert_round_trip(load_spec(ROOT / "examples" / f))


def test_round_trip_of_overrides_potential_tables_and_explicit_starts():
    text = BASE.replace("agents = 3", "agents = 4").replace(
        "spacing = 0.5", 'spacing = 0.5\n[swarm.potential]\ninitial = "(r - d)**2/(r*(R - r))"'
        '\nother = "(r - d)**2/r"') + (
        '[agent.2]\ncost = "rx**2 + (ry - 1)**2"\n[agent.4]\ncost = "rx**2 + (ry - 1)**2"\n'
        "[simulation]\npositions = [[0.0, -0.0], [0.1, 1e-300], [1.5, 2.0], [3.0, 0.0]]\n")
    p = parse_spec(text)
    out = assert_round_trip(p)
    assert "[agent.2]" in out and "[agent.4]" in out and "[agent.1]" not in out
    assert "[swarm.potential]" in out and "1e-300" in out and "-0.0" in out


def test_shared_cost_is_the_most_common_one():
    # the spec's own shared cost is used by one agent, the other three share an override
    text = BASE.replace("agents = 3", "agents = 4") + "".join(
        f'[agent.{k}]\ncost = "rx**2"\n' for k in (2, 3, 4))
    p = parse_spec(text)
    out = assert_round_trip(p)
    assert 'cost = "rx**2"' in out.split("\n[")[0] and "[agent.1]" in out
    assert out.count("[agent.") == 1


def test_written_spec_is_never_costlier_to_load():
    """The loader derives every override on its own; choosing the shared cost by the
    work it saves keeps a spec near MAX_DERIVE_WORK loadable after dumping.  Here
    agents 2-4 share a heavy cost (about 0.7 MAX_DERIVE_WORK) and agent 1 overrides it:
    writing agent 1's cost as the shared one would make three heavy overrides (2.1 MAX)."""
    heavy = "*".join(f"(rx + {j})" for j in range(1, 16)) + " + ry**2"
    text = BASE.replace("agents = 3", "agents = 4").replace(
        '"(rx - i)**2 + ry**2"', f'"{heavy}"') + '[agent.1]\ncost = "rx**2 + ry**2"\n'
    p = parse_spec(text)
    from symbolic.spec import _template_work
    assert 3 * _template_work(p.costs[1], 2, {"rx", "ry", "t"}) > MAX_DERIVE_WORK
    out = assert_round_trip(p)
    assert out.count(heavy) == 1 and out.count("[agent.") == 1


def test_sources_with_quotes_backslashes_and_tabs_are_escaped():
    src = '\trx**2 + ry**2  # a "comment" with \\ and \\" and \'\''
    p = parse_spec(BASE.replace('"(rx - i)**2 + ry**2"', toml_string(src)))
    assert p.costs[0].source == src
    out = assert_round_trip(p)
    assert "\t" not in out and '\\"comment\\"' in out


def test_toml_string_escapes_everything_toml_needs():
    import tomllib
    for s in ["", 'a"b', "a\\b", "\x00\x01\x1f\x7f", "tab\tnl\nc\rf\fb\b", "é€\U0001F600",
              "'''", '"""', "\\u0041"]:
        assert tomllib.loads(f"k = {toml_string(s)}")["k"] == s
        assert toml_string(s).isascii()
    with pytest.raises(ValueError, match="surrogate"):
        toml_string("\ud800")


def test_dump_spec_comments():
    p = parse_spec(BASE)
    out = dump_spec(p, comments=["one", "two\nlines — ok"])
    assert out.startswith("# one\n# two\n# lines — ok\n")
    assert parse_spec(out) == p
    with pytest.raises(ValueError, match=r"comments\[0\]"):
        dump_spec(p, comments=["bad \x00 char"])
    with pytest.raises(TypeError):
        dump_spec({"name": "x"})


# --- the [law] table (symbolic.law) ----------------------------------------------

LAW_BASE = Path(__file__).resolve().parents[1] / "examples" / "paper_single.toml"


@pytest.mark.parametrize("extra, key", [
    ('blocks = ["pairwise", "nope"]', "law.blocks[1]"),
    ('blocks = "sgn"', "law.blocks[0]"),
    ('blocks = ["pairwise"]\nwidth = 1', "law.width"),
    ('blocks = ["boundary-sat"]\nepsilon = 0', "law.epsilon"),
    ('blocks = ["boundary-tanh"]\nepsilon = -1e-3', "law.epsilon"),
    ('blocks = ["pairwise", "adaptive"]\ngamma = -1', "law.gamma"),
    ('blocks = ["adaptive"]', "law.blocks"),      # the printed single law: no edge terms
    ('epsilon = 0.1', "law.epsilon"),
    ('blocks = ["pairwise", "extension"]', "law.blocks"),
    ('blocks = ["boundary-sat", "boundary-tanh"]', "law.blocks"),
    ('blocks = ["adaptive", "adaptive"]', "law.blocks[1]"),
])
def test_bad_law_tables_name_the_key(extra, key):
    with pytest.raises(SpecError) as err:
        parse_spec(LAW_BASE.read_text() + "\n[law]\n" + extra + "\n")
    assert err.value.key == key, str(err.value)


@pytest.mark.parametrize("block", ["pairwise", "extension"])
def test_single_integrator_laws_refuse_the_double_integrator(block):
    text = (LAW_BASE.parent / "paper_double.toml").read_text()
    with pytest.raises(SpecError, match="single-integrator law") as err:
        parse_spec(text + f'\n[law]\nblocks = ["{block}"]\n')
    assert err.value.key == "law.blocks[0]"


def test_weighted_refuses_a_hessian_that_is_not_constant():
    from symbolic.derive import derive
    text = LAW_BASE.read_text().replace('cost = "', 'cost = "rx**4 + ', 1)
    with pytest.raises(SpecError, match="constant Hessian") as err:
        derive(parse_spec(text + '\n[law]\nblocks = ["pairwise", "weighted"]\n'))
    assert err.value.key == "law.blocks"


def test_default_law_is_the_paper_and_dumps_as_before():
    p = load_spec(LAW_BASE)
    q = parse_spec(LAW_BASE.read_text() + '\n[law]\nblocks = ["paper"]\n')
    assert p.law.is_default and q == p and "[law]" not in dump_spec(q)
    r = parse_spec(LAW_BASE.read_text() + '\n[law]\nblocks = ["boundary-tanh", "pairwise"]\n')
    assert r.law.blocks == ("pairwise", "boundary-tanh") and r.law.epsilon == 0.05
    assert_round_trip(r)
