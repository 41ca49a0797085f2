"""The strategies of verify.testing.strategies check their arguments where they are
called and raise InvalidArgument naming the argument (as Hypothesis' own do), never
later as a SpecError from a drawn spec."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import find
from hypothesis import strategies as st
from hypothesis.errors import InvalidArgument

from symbolic.spec import MAX_AGENTS, parse_spec
from verify.testing import strategies as S
from verify.testing.fuzz import perturbations

COSTS = S.Costs(("x",), 2, (S.Coordinate("{U}**2", (S.Term("i", "1"),)),))

BAD = [
    # (call, the argument the message names)
    (lambda: S.swarm_sizes(1), "min_size=1"),
    (lambda: S.swarm_sizes(2, 1), "max_size=1 must be >= 2"),
    (lambda: S.swarm_sizes(5, 3), "max_size=3 < min_size=5"),
    (lambda: S.swarm_sizes(2, MAX_AGENTS + 1), f"max_size={MAX_AGENTS + 1}"),
    (lambda: S.swarm_sizes(2.0, 4), "min_size=2.0"),
    (lambda: S.swarm_sizes(True, 4), "min_size=True"),
    (lambda: S.dimensions(()), "choices=()"),
    (lambda: S.dimensions((1, 4)), "choices[1]=4"),
    (lambda: S.dimensions(2), "choices=2"),
    (lambda: S.swarm_geometries([(3.0, 0.5), (1.0, 2.0)]), "choices[1][1]=2.0 >= choices[1][0]=1.0"),
    (lambda: S.swarm_geometries([(3.0, -0.5)]), "choices[0][1]=-0.5"),
    (lambda: S.swarm_geometries([(float("nan"), 0.5)]), "choices[0][0]=nan"),
    (lambda: S.swarm_geometries([3.0]), "choices[0]=3.0"),
    (lambda: S.terms(coefs=("7",)), "coefs[0]='7'"),
    (lambda: S.terms(bases=("sin(t)",)), "bases[0]='sin(t)'"),
    (lambda: S.signals(0), "max_terms=0"),
    (lambda: S.costs_in_class(0, 3), "m=0"),
    (lambda: S.costs_in_class(4, 3), "m=4"),
    (lambda: S.costs_in_class(2, 1), "N=1"),
    (lambda: S.costs_in_class(2, 3, sigmas=(3.0,)), "sigmas[0]=3.0"),
    (lambda: S.costs_in_class(2, 3, max_overrides=-1), "max_overrides=-1"),
    (lambda: S.costs_in_class(2, 3, max_terms=0), "max_terms=0"),
    (lambda: S.costs_outside_class(2, 3, shapes=("x**2",)), "shapes[0]='x**2'"),
    (lambda: S.costs_outside_class(2, 3, shapes=("{U}**2 + {j}",)), "shapes[0]="),
    (lambda: S.costs_outside_class(2, 3, shapes=("{U",)), "shapes[0]="),
    (lambda: S.initial_configurations(3, 2, 1.0, 1.0), "d=1.0 >= R=1.0"),
    (lambda: S.initial_configurations(1, 2, 3.0, 0.5), "N=1"),
    (lambda: S.initial_configurations(3, 0, 3.0, 0.5), "m=0"),
    (lambda: S.initial_configurations(3, 2, 3.0, 0.5, (0.0,)), "center="),
    (lambda: S.initial_configurations(3, 2, 3.0, 0.5, min_sep=0.0), "min_sep=0.0"),
    (lambda: S.initial_configurations(3, 2, 3.0, 0.5, max_edge=0.1), "max_edge=0.1"),
    (lambda: S.initial_configurations(3, 2, 3.0, 0.5, max_edge=1.5), "max_edge=1.5"),
    (lambda: S.initial_configurations(3, 2, 3.0, 0.5, decimals=-1), "decimals=-1"),
    (lambda: S.initial_velocities(0, 2), "N=0"),
    (lambda: S.initial_velocities(3, 2, scale=-1.0), "scale=-1.0"),
    (lambda: S.initial_velocities(3, 2, scale=float("inf")), "scale=inf"),
    (lambda: S.gains("triple", COSTS, 3.0, 0.5, 1.0), "dynamics='triple'"),
    (lambda: S.gains("single", "x**2", 3.0, 0.5, 1.0), "costs='x**2'"),
    (lambda: S.gains("single", COSTS, 3.0, 0.5, 0.0), "t_end=0.0"),
    (lambda: S.gains("single", COSTS, 3.0, 0.5, 1.0, meets=1), "meets=1"),
    (lambda: S.gains("double", COSTS, 3.0, 0.5, 1.0, alphas=(0.0,)), "alphas[0]=0.0"),
    (lambda: S.gains("single", COSTS, 3.0, 0.5, 1.0, alphas=(-1.0,)), "alphas[0]=-1.0"),
    (lambda: S.gains("single", COSTS, 3.0, 0.5, 1.0, taus=(0.0,)), "taus[0]=0.0"),
    (lambda: S.gains("single", COSTS, 3.0, 0.5, 1.0, margins=(0.5,)), "margins[0]=0.5"),
    (lambda: S.gains("single", COSTS, 3.0, 0.5, 1.0, shortfalls=(1.0,)), "shortfalls[0]=1.0"),
    (lambda: S.problems("triple"), "dynamics='triple'"),
    (lambda: S.problems(["single", "quad"]), "dynamics[1]='quad'"),
    (lambda: S.problems(sizes=1), "sizes=1"),
    (lambda: S.problems(sizes=[2, 1]), "sizes[1]=1"),
    (lambda: S.problems(dims=5), "dims=5"),
    (lambda: S.problems(geometries=(3.0, 0.5)), "geometries[0]=3.0"),
    (lambda: S.problems(geometries=[(0.5, 3.0)]), "geometries[0][1]=3.0 >= geometries[0][0]=0.5"),
    (lambda: S.problems(costs="x**2"), "costs='x**2'"),
    (lambda: S.problems(t_end=-1.0), "t_end=-1.0"),
    (lambda: S.problems(dt=0.0), "dt=0.0"),
    (lambda: S.problems(dt=2.0, t_end=1.0), "dt=2.0 > t_end=1.0"),
    (lambda: S.problems(integrator="rk4"), "integrator='rk4'"),
    (lambda: S.problems(in_class="yes"), "in_class='yes'"),
    (lambda: S.problems(meets="yes"), "meets='yes'"),
    (lambda: S.problems(gain_options={"alpha": [1.0]}), "gain_options"),
    (lambda: S.problems("double", gain_options={"alphas": [0.0]}), "alphas[0]=0.0"),
    (lambda: S.problems(gain_options=[1]), "gain_options=[1]"),
    (lambda: S.problems(colour=1), "problems"),
    (lambda: perturbations("spec.toml"), "problem='spec.toml'"),
]


@pytest.mark.parametrize("call, named", BAD, ids=[b[1] for b in BAD])
def test_bad_arguments_raise_where_the_strategy_is_called(call, named):
    with pytest.raises(InvalidArgument) as err:
        call()          # no draw, no .example(): the call itself raises
    assert named in str(err.value)


def test_good_arguments_build_strategies():
    for strategy in (S.swarm_sizes(), S.swarm_sizes(2, 2), S.dimensions([1, 3]),
                     S.swarm_geometries([(3, 1)]), S.terms(), S.signals(3),
                     S.costs_in_class(3, 2, max_overrides=0), S.costs_outside_class(2, 3),
                     S.initial_configurations(3, 2, 3.0, 0.5, np.zeros(2), max_edge=1 / 6),
                     S.initial_velocities(2, 1, scale=0.0),
                     S.gains("double", COSTS, 3.0, 0.5, 1.0, meets=None),
                     S.problems(["single", "double"], sizes=st.just(2), dims=[1],
                                geometries=[(3.0, 0.5)], gain_options={"taus": [1.0]})):
        assert isinstance(strategy, st.SearchStrategy)


def test_shrink_targets_are_the_documented_ones():
    """The minimal examples the docstrings promise (what Hypothesis shrinks towards)."""
    assert find(S.swarm_sizes(3, 9), lambda n: True) == 3
    assert find(S.dimensions(), lambda m: True) == 1
    assert find(S.swarm_geometries(), lambda g: True) == (3.0, 0.5)
    assert find(S.signals(), lambda s: True) == (S.Term("i", "1"),)
    assert find(S.initial_velocities(2, 2), lambda v: True) == ((0.0, 0.0), (0.0, 0.0))
    chain = find(S.initial_configurations(3, 1, 3.0, 0.5), lambda x: True)
    assert chain == ((-1.0,), (0.0,), (1.0,))      # r = 1, the simplest float in [0.5, 2.7]
    c = find(S.costs_in_class(1, 3), lambda c: True)
    assert c.sigma == 2.0 and c.overrides == () and c.cost_text() == "(x - i)**2"


def test_spec_text_is_dump_spec_of_a_validated_problem():
    text = S.spec_text(dynamics="single", costs=COSTS, R=3.0, d=0.5, alpha=1.0, beta=2.0,
                       tau=1.0, t_end=2.0, dt=1e-3, positions=[[0.0], [0.5]],
                       comments=["two\nlines"])
    p = parse_spec(text)
    assert text.startswith("# two\n# lines\n") and p.simulation.positions == ((0.0,), (0.5,))
    from symbolic.spec import SpecError, dump_spec
    assert dump_spec(p, comments=["two\nlines"]) == text
    with pytest.raises(SpecError, match="swarm.spacing"):
        S.spec_text(dynamics="single", costs=COSTS, R=0.5, d=3.0, alpha=1.0, beta=2.0,
                    tau=1.0, t_end=2.0, dt=1e-3)
