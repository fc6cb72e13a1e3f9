"""Stacking scenario systems into one (``gearing_opt.system.stack.stack_systems``; issue 10, robust design).

What these tests guard against:

- a stack whose response is not each scenario's own response side by side (wrong blocks, B or D rows taken
  from the wrong scenario, commands permuted): random 1-4-surface section systems and random dense systems
  (every matrix filled), each output to 1e-12 of its scale, states too;
- a stack whose divergence is not the smallest scenario's (the block-diagonal pencil's eigenvalues are the
  union of the scenarios');
- inputs given in another order in one scenario (the stack must follow the names, not the positions);
- names and shapes: ``<scenario>:<output>``, units carried, mismatched inputs and bad scenario names refused.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gearing_opt.system import LinearAeroelasticSystem, section_system
from gearing_opt.system.stack import scenario_output, stack_systems

from .test_system_section import random_section, random_surfaces


def random_dense(rng: np.random.Generator, n: int, m: int, p: int, inputs: tuple[str, ...]) -> LinearAeroelasticSystem:
    """Every matrix random (K well conditioned); outputs y0.., states x0.."""
    K = np.eye(n) * 5.0 + rng.normal(size=(n, n)) * 0.5
    return LinearAeroelasticSystem(K=K, A=rng.normal(size=(n, n)) * 1e-2, B0=rng.normal(size=(n, m)),
                                   B1=rng.normal(size=(n, m)) * 1e-2, C0=rng.normal(size=(p, n)),
                                   C1=rng.normal(size=(p, n)) * 1e-2, D0=rng.normal(size=(p, m)),
                                   D1=rng.normal(size=(p, m)) * 1e-2, states=tuple(f"x{k}" for k in range(n)),
                                   inputs=inputs, outputs=tuple(f"y{k}" for k in range(p)),
                                   output_units=tuple("-" for _ in range(p)))


def random_scenarios(rng: np.random.Generator, k: int, n_surf: int) -> dict[str, LinearAeroelasticSystem]:
    """k section systems of the same surface names (different derivatives, stiffness, section)."""
    return {f"sc-{j}": section_system(random_section(rng), random_surfaces(rng, n_surf)) for j in range(k)}


def _compare(systems: dict[str, LinearAeroelasticSystem], stack: LinearAeroelasticSystem, q: np.ndarray,
             u: np.ndarray) -> None:
    y = stack.response(q, u)
    x = stack.solve(q, u)
    for name, sys in systems.items():
        cols = [sys.find_input(s) for s in stack.inputs]
        uu = np.empty_like(u)
        uu[:, cols] = u  # the scenario's own input order
        own = sys.response(q, uu)
        scale = max(float(np.max(np.abs(own))), 1e-300)
        for j, out in enumerate(sys.outputs):
            got = y[:, stack.find_output(scenario_output(name, out))]
            np.testing.assert_allclose(got, own[:, j], rtol=0, atol=1e-12 * scale, err_msg=f"{name}:{out}")
            assert stack.output_unit(scenario_output(name, out)) == sys.output_units[j]
        xs = sys.solve(q, uu)
        for j, st in enumerate(sys.states):
            got = x[:, stack.find_state(scenario_output(name, st))]
            np.testing.assert_allclose(got, xs[:, j], rtol=0, atol=1e-12 * max(float(np.max(np.abs(xs))), 1e-300))


@pytest.mark.parametrize("n_surf", [1, 3, 4])
def test_stack_response_is_each_scenarios_response(n_surf: int) -> None:
    rng = np.random.default_rng(7 + n_surf)
    for k in (1, 2, 4):
        for _ in range(4):
            systems = random_scenarios(rng, k, n_surf)
            stack = stack_systems(systems)
            qmax = 0.9 * stack.divergence_pressure() if math.isfinite(stack.divergence_pressure()) else 500.0
            q = np.linspace(0.0, qmax, 7)
            u = rng.normal(size=(q.size, n_surf)) * 0.2
            _compare(systems, stack, q, u)
            assert stack.shape == (sum(s.shape[0] for s in systems.values()), n_surf,
                                   sum(s.shape[2] for s in systems.values()))


def test_dense_systems_with_permuted_inputs() -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        m = int(rng.integers(1, 5))
        names = tuple(f"u{j}" for j in range(m))
        systems = {}
        for k in range(int(rng.integers(2, 5))):
            perm = tuple(names[j] for j in rng.permutation(m))
            systems[f"s{k}"] = random_dense(rng, int(rng.integers(0, 4)), m, int(rng.integers(1, 5)), perm)
        stack = stack_systems(systems)
        assert stack.inputs == next(iter(systems.values())).inputs
        q = np.array([0.0, 1.0, 3.0])
        _compare(systems, stack, q, rng.normal(size=(3, m)))


def test_stack_divergence_is_the_smallest_scenarios() -> None:
    rng = np.random.default_rng(11)
    seen_finite = 0
    for _ in range(30):
        systems = random_scenarios(rng, int(rng.integers(1, 5)), int(rng.integers(1, 5)))
        stack = stack_systems(systems)
        own = min(s.divergence_pressure() for s in systems.values())
        if math.isfinite(own):
            seen_finite += 1
            assert stack.divergence_pressure() == pytest.approx(own, rel=1e-12)
            # and the stack is singular there: det(K - q A) of the smallest scenario's block vanishes
            kq = stack.K - own * stack.A
            assert np.min(np.abs(np.linalg.svd(kq, compute_uv=False))) <= 1e-9 * np.linalg.norm(kq, 2)
        else:
            assert math.isinf(stack.divergence_pressure())
        union = np.sort(np.concatenate([s.divergence_pressures() for s in systems.values()]))
        np.testing.assert_allclose(stack.divergence_pressures(), union, rtol=1e-10)
    assert seen_finite > 10


def test_names_and_refusals() -> None:
    rng = np.random.default_rng(5)
    a = section_system(random_section(rng), random_surfaces(rng, 2))
    b = section_system(random_section(rng), random_surfaces(rng, 3))
    stack = stack_systems({"nominal": a, "tab-weak_2": a})
    assert stack.outputs[: len(a.outputs)] == tuple(f"nominal:{o}" for o in a.outputs)
    assert stack.find_output("tab-weak_2:lift") == len(a.outputs)
    assert stack.states == tuple(f"nominal:{s}" for s in a.states) + tuple(f"tab-weak_2:{s}" for s in a.states)
    with pytest.raises(ValueError, match="inputs.*must match"):
        stack_systems({"a": a, "b": b})
    with pytest.raises(ValueError, match="scenario name"):
        stack_systems({"Bad Name": a})
    with pytest.raises(ValueError, match="at least one"):
        stack_systems({})
    twice = stack_systems({"outer": stack})  # a stack of stacks: prefixes nest
    assert twice.outputs[0] == "outer:nominal:lift"
    with pytest.raises(ValueError, match="output name"):  # prefixes are for stacked names only
        LinearAeroelasticSystem(K=a.K, A=a.A, B0=a.B0, B1=a.B1, C0=a.C0, C1=a.C1, D0=a.D0, D1=a.D1, states=a.states,
                                inputs=a.inputs, outputs=("Lift",) + a.outputs[1:], output_units=a.output_units)
    with pytest.raises(ValueError, match="input name"):
        LinearAeroelasticSystem(K=a.K, A=a.A, B0=a.B0, B1=a.B1, C0=a.C0, C1=a.C1, D0=a.D0, D1=a.D1, states=a.states,
                                inputs=("x:s0",) + a.inputs[1:], outputs=a.outputs, output_units=a.output_units)
