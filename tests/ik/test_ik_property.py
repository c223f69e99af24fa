"""Property test of the task-priority IK over random stacks (issue 17).

At random states of the paper's UVMS (9 dof) and of the Bravo 7 on the paper's box
(12 dof), random stacks of 2 to 4 levels (equality and range tasks; ranges drawn both
around the current value, inactive, and away from it, active; some levels conflicting
with higher ones) are solved by every solver:

* the default (:data:`uvms_pin.ik.DEFAULT_SOLVER`), the cascade with DAQP, the cascade with
  OSQP and the closed form (zero damping; equality stacks only, since it takes range
  tasks through their activation, not as bounds);
* strict priority: adding the lower levels never worsens a higher level's residual beyond
  1e-9 (1e-4 for OSQP), relative to max(1, the residual);
* the exact solvers agree to 1e-8 relative to max(1, |zeta|), OSQP to 1e-4;
* every result names the solver that produced it, with no fallback (allow_fallback=False,
  and ``IkResult.fallbacks == 0``); DAQP's hierarchical mode may hand a relaxed level whose
  polish is rejected to DAQP's own cascade, labelled "daqp-hierarchical+cascade".
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

import uvms_pin
from uvms_pin import ik

ROOT = Path(__file__).resolve().parents[2]
DEG = math.pi / 180.0
N_STATES = 55  # per system: >= 100 states in all
EXACT_TOL = 1e-8
PRIORITY_TOL = {"exact": 1e-9, "osqp": 1e-4}


def _load(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return uvms_pin.load_system(ROOT / "configs" / name)


@pytest.fixture(scope="module", params=["paper_case_study.yaml", "bravo7_on_paper_box.yaml"])
def system(request):
    return _load(request.param)


def _state(system, rng):
    eta = np.concatenate([rng.uniform(-1, 1, 3), rng.uniform(-0.4, 0.4, 3)])
    q = rng.uniform(-2.0, 2.0, system.n_joints)
    q[1] = math.copysign(rng.uniform(0.3, 2.0), q[1])
    return system.state(eta, q)


def _equality(system, rng, st):
    kind = int(rng.integers(0, 5))
    if kind == 0:
        return ik.EndEffectorPositionTask(rng.uniform(-2, 2, 3), rng.uniform(0.5, 2))
    if kind == 1:
        return ik.RollPitchTask(tuple(rng.uniform(-0.3, 0.3, 2)))
    if kind == 2:
        return ik.VehicleYawTask(float(rng.uniform(-1, 1)))
    if kind == 3:
        return ik.VehiclePositionTask(rng.uniform(-1, 1, 3), 0.7)
    return ik.JointTask(int(rng.integers(0, system.n_joints)), float(rng.uniform(-1, 1)))


def _range(system, rng, st):
    j = int(rng.integers(0, system.n_joints))
    q = float(st.q[j])
    if rng.uniform() < 0.5:  # around q: inactive
        return ik.JointRangeTask(j, q - rng.uniform(0.2, 1.0), q + rng.uniform(0.2, 1.0))
    if rng.uniform() < 0.5:  # away from q: active
        lo = q + rng.uniform(0.1, 0.5)
        return ik.JointRangeTask(j, lo, lo + rng.uniform(0.2, 1.0), 1.0)
    return ik.RollPitchRangeTask(rng.uniform(2, 20) * DEG, rng.uniform(0.5, 2), margin=0.5 * DEG)


def _stack(system, rng, st, ranges: bool):
    levels = []
    for _ in range(int(rng.integers(2, 5))):
        if ranges and rng.uniform() < 0.4:
            levels.append(_range(system, rng, st))
        elif levels and rng.uniform() < 0.3:  # conflict: the same task, another target
            twin = levels[int(rng.integers(0, len(levels)))]
            twin = twin[0] if isinstance(twin, list) else twin
            if isinstance(twin, ik.JointTask):
                levels.append(ik.JointTask(twin.joint if hasattr(twin, "joint") else 0,
                                           float(rng.uniform(-1, 1))))
            else:
                levels.append([_equality(system, rng, st), _equality(system, rng, st)])
        else:
            levels.append([_equality(system, rng, st)
                           for _ in range(int(rng.integers(1, 3)))])
    return levels


def _solvers(system, levels, weights, equality_only):
    kw = {"weights": weights, "allow_fallback": False}
    out = {
        ik.DEFAULT_SOLVER: (ik.HqpIK(system, levels, **kw), "exact"),
        "hqp/daqp": (ik.HqpIK(system, levels, solver="daqp", **kw), "exact"),
        "hqp/osqp": (ik.HqpIK(system, levels, solver="osqp", **kw), "osqp"),
    }
    if equality_only:
        out["closed-form"] = (ik.NullspaceIK(system, levels, weights=weights, damping=0.0,
                                             damping_max=0.0), "exact")
    return out


def _check(system, rng, ranges):
    weights = np.concatenate([np.full(6, 10.0), np.ones(system.n_joints)])
    n_relaxed = n_active = 0
    for _ in range(N_STATES):
        st = _state(system, rng)
        levels = _stack(system, rng, st, ranges)
        eq_only = not any(isinstance(t, ik.RangeTask) for lv in levels
                          for t in (lv if isinstance(lv, list) else [lv]))
        results = {}
        for name, (solver, kind) in _solvers(system, levels, weights, eq_only).items():
            res = solver.solve(st)
            # the solver named; DAQP's hierarchical mode may finish a relaxed range level
            # with DAQP's own cascade ("+cascade"), never with another solver
            assert res.solver in (name, f"{name}+cascade"), (name, res.solver)
            assert "fallback" not in res.solver
            assert res.fallbacks == 0, (name, res.solver)
            results[name] = res
            # strict priority: the levels below never worsen a level above
            for k in range(len(levels) - 1):
                part = type(solver)(system, levels[:k + 1], **(
                    {"weights": weights, "damping": 0.0, "damping_max": 0.0}
                    if name == "closed-form" else
                    {"weights": weights, "solver": solver.solver, "allow_fallback": False}
                )).solve(st)
                for j in range(k + 1):
                    a, b = res.levels[j].residual, part.levels[j].residual
                    assert a <= b + PRIORITY_TOL[kind] * max(1.0, b), (name, k, j, a, b)
        ref = results[ik.DEFAULT_SOLVER]
        scale = max(1.0, float(np.abs(ref.zeta_d).max()))
        for name, res in results.items():
            tol = 1e-4 if name == "hqp/osqp" else EXACT_TOL
            np.testing.assert_allclose(res.zeta_d, ref.zeta_d, atol=tol * scale, rtol=0,
                                       err_msg=name)
        n_relaxed += ref.status == "relaxed"
        n_active += any(lv.status == "ok" for lv, t in zip(ref.levels, levels, strict=True)
                        if isinstance(t, ik.RangeTask))
    return n_relaxed, n_active


def test_equality_stacks_all_solvers_agree(system):
    n_relaxed, _ = _check(system, np.random.default_rng(1717), ranges=False)
    assert n_relaxed > 5  # conflicting levels were exercised


def test_stacks_with_range_tasks(system):
    n_relaxed, n_active = _check(system, np.random.default_rng(1718), ranges=True)
    assert n_relaxed > 5 and n_active > 3


def test_allow_fallback_false_is_a_config_key():
    """control.ik.allow_fallback: false reaches the solver (a failure then raises)."""
    import copy

    import uvms_pin
    from uvms_pin.control.loop import ControlLoop

    from ..conftest import CONFIGS

    raw = copy.deepcopy(dict(uvms_pin.load_config(CONFIGS / "paper_scheme2.yaml").raw))
    raw["control"]["ik"]["allow_fallback"] = False
    system = uvms_pin.load_system(uvms_pin.load_config(raw, base_dir=CONFIGS))
    assert ControlLoop.from_config(system).ik.allow_fallback is False
