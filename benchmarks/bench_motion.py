"""Cost of one motion-control step (eq. 16-30), and how it grows with the number of joints.

* Case study (9 dof): virtual decomposition (VD, restoring and full regressors), the
  sliding-mode regulator (eq. 16) and its model-based variant (eq. 19).
* Planar chains of n = 3, 6, 12, 24 joints on the case-study vehicle (URDF generated into
  a temporary folder): VD with both regressors against a dense joint-space adaptive law
  built on eq. 8 -- M(q) from ``crba``, M zeta_ref_dot, the whole-system rigid-body
  regressor Y ((6+n) x 10(n+1), ``computeJointTorqueRegressor``), Y theta_hat and the
  update Y^T s -- whose cost grows with (6+n)^2.  The exponent k of t ~ n^k is fitted by
  least squares on log t against log n.
* Speed tricks of the VD controller against the plain code, at the state the scheme-2 run
  (``configs/paper_scheme2.yaml``) reaches after ``--settle`` s, interleaved round by round
  with one whole control step of that run (``bench_control.step_cases``): the time each
  trick saves, as a share of one VD ``compute`` call and of one control step.  The project
  keeps such a trick only where it saves more than 5 % of its step.

Times are per call [us]: median, min and max over the repeats of ``--number`` calls each;
ratios are taken within this run.  ``--quick`` runs everything once (a smoke test).

    python benchmarks/bench_motion.py            # the table in docs/motion_control.md
    python benchmarks/bench_motion.py --quick
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import platform
import tempfile
import timeit
from pathlib import Path

import numpy as np
import pinocchio as pin
from bench_control import SCHEME2, settle, step_cases
from common import Stats, interleaved

import uvms_pin
from uvms_pin.control import MotionReference, make_motion_controller
from uvms_pin.control.motion import VirtualDecompositionController
from uvms_pin.physics import kinematics as kin
from uvms_pin.physics.hydrodynamics import cross_rows
from uvms_pin.sim.simulator import Measurement

ROOT = Path(__file__).resolve().parent.parent
JOINTS = (3, 6, 12, 24)


def chain_urdf(n: int, link_length: float = 0.5, link_mass: float = 5.0) -> str:
    """URDF text: the case-study vehicle box with an n-joint planar arm (joints about y)."""
    r = 0.05
    i_axial = 0.5 * link_mass * r * r
    i_cross = link_mass * (3 * r * r + link_length ** 2) / 12.0
    parts = ['<?xml version="1.0"?>', f'<robot name="chain{n}">',
             '<link name="vehicle"><inertial><origin xyz="0 0 0.05"/><mass value="1020"/>'
             '<inertia ixx="106.25" ixy="0" ixz="0" iyy="361.25" iyz="0" izz="425"/>'
             '</inertial><collision><geometry><box size="2 1 0.5"/></geometry></collision>'
             '</link>']
    parent, xyz = "vehicle", "1 0 0"
    for k in range(1, n + 1):
        parts.append(
            f'<joint name="joint{k}" type="revolute"><parent link="{parent}"/>'
            f'<child link="link{k}"/><origin xyz="{xyz}"/><axis xyz="0 1 0"/>'
            '<limit lower="-3.14" upper="3.14" effort="2000" velocity="2"/></joint>'
            f'<link name="link{k}"><inertial><origin xyz="{link_length / 2} 0 0"/>'
            f'<mass value="{link_mass}"/><inertia ixx="{i_axial}" ixy="0" ixz="0" '
            f'iyy="{i_cross}" iyz="0" izz="{i_cross}"/></inertial><collision>'
            f'<origin xyz="{link_length / 2} 0 0" rpy="0 1.5707963267948966 0"/>'
            f'<geometry><cylinder radius="{r}" length="{link_length}"/></geometry>'
            '</collision></link>')
        parent, xyz = f"link{k}", f"{link_length} 0 0"
    parts.append(f'<joint name="tip" type="fixed"><parent link="{parent}"/>'
                 f'<child link="end_effector"/><origin xyz="{link_length} 0 0"/></joint>'
                 '<link name="end_effector"/></robot>')
    return "\n".join(parts)


class DenseAdaptive:
    """Joint-space adaptive law on eq. 8 (the dense alternative VD avoids).

    zeta_ref = zeta_r + Lambda e (e as in eq. 18), s = zeta_ref - zeta;
    tau = M(q) zeta_ref_dot + Y(q, zeta, zeta_ref_dot) theta_hat + K_D s, with
    theta_hat += dt Gamma Y^T s.  M from crba (dense), Y the whole-system rigid regressor.
    """

    def __init__(self, system: uvms_pin.System) -> None:
        self.model = system.model
        self.data = self.model.createData()
        nb = self.model.njoints - 1
        self.theta = np.concatenate([self.model.inertias[j].toDynamicParameters()
                                     for j in range(1, nb + 1)])
        self.k_d = np.full(system.nv, 100.0)
        self.lam = np.full(system.nv, 1.0)
        self.gamma = 1e-3

    def compute(self, m: Measurement, ref: MotionReference, dt: float) -> np.ndarray:
        model, data = self.model, self.data
        e = pin.difference(model, m.q_pin, ref.q_pin_r)
        zeta_ref = ref.zeta_r + self.lam * e
        s = zeta_ref - m.v
        a_ref = ref.zeta_r_dot + self.lam * (ref.zeta_r - m.v)
        M = pin.crba(model, data, m.q_pin)
        M = np.triu(M) + np.triu(M, 1).T
        Y = pin.computeJointTorqueRegressor(model, data, m.q_pin, m.v, a_ref)
        tau = M @ a_ref + Y @ self.theta + self.k_d * s
        self.theta += dt * self.gamma * (Y.T @ s)
        return tau


def _case(system: uvms_pin.System, rng: np.random.Generator):
    n = system.n_joints
    eta = np.array([0.1, -0.05, 0.02, 0.2, -0.1, 0.05])
    q = rng.uniform(-0.8, 0.8, n)
    m = Measurement(0.0, kin.paper_to_pin_q(eta, q), rng.normal(0, 0.1, system.nv), np.zeros(3))
    # small per-joint reference offsets: the per-body attitude errors (cumulative along the
    # chain) stay far from 180 deg, where AttitudeError falls back to a per-body loop
    ref = MotionReference(kin.paper_to_pin_q(np.zeros(6), q + rng.normal(0, 0.005, n)),
                          rng.normal(0, 0.05, system.nv), rng.normal(0, 0.05, system.nv))
    return m, ref


class RestoringCrossProducts(VirtualDecompositionController):
    """VD with the restoring regressor's former fast path (removed from the controller):
    Y' theta = [-z theta_0; z x theta_m] and Y'^T s = [-z . s_lin; s_ang x z] from one
    row-wise cross product of stacked factors, Y' never formed, views made once.  The
    controller now fills Y' and takes the general path of both regressors (two einsums)."""

    def __init__(self, system: uvms_pin.System, params=None) -> None:
        super().__init__(system, params)
        nb, s, f_r, th = self.nb, self.s, self.f_r, self.theta_hat
        self._lhs, self._rhs, self._out = (np.zeros((2 * nb, 3)) for _ in range(3))
        self._tmp = np.zeros((nb, 3))
        self._z_lhs, self._th_m_rhs = self._lhs[:nb], self._rhs[:nb]
        self._s_ang_lhs, self._z_rhs = self._lhs[nb:], self._rhs[nb:]
        self._z_x_th_m, self._s_ang_x_z = self._out[:nb], self._out[nb:]
        self._s_lin, self._s_ang, self._f_lin, self._f_ang = (s[:, :3], s[:, 3:], f_r[:, :3],
                                                              f_r[:, 3:])
        self._th_0, self._th_m = th[:, :1], th[:, 1:]
        step = self._scratch.theta_step
        self._step_0, self._step_m = step[:, 0], step[:, 1:]

    def _add_regressor_terms(self) -> None:
        z = self.z
        np.copyto(self._z_lhs, z)
        np.copyto(self._th_m_rhs, self._th_m)
        np.copyto(self._s_ang_lhs, self._s_ang)
        np.copyto(self._z_rhs, z)
        cross_rows(self._lhs, self._rhs, self._out)
        np.multiply(z, self._th_0, out=self._tmp)
        self._f_lin -= self._tmp
        self._f_ang += self._z_x_th_m
        np.multiply(z, self._s_lin, out=self._tmp)
        np.sum(self._tmp, axis=1, out=self._step_0)
        np.negative(self._step_0, out=self._step_0)
        np.copyto(self._step_m, self._s_ang_x_z)


class FullThreeCrossProducts(VirtualDecompositionController):
    """VD whose full regressor takes its three cross products (w x e_p, eps~ x w~, w x v)
    by three calls instead of one call on stacked factors."""

    def _cross_products(self) -> None:
        fs, v, e = self._full_scratch, self.v, self.e
        cross_rows(v[:, 3:], e[:, :3], fs.w_x_e_pos)
        cross_rows(e[:, 3:], fs.w_err, fs.eps_x_w_err)
        cross_rows(v[:, 3:], v[:, :3], fs.w_x_v_lin)


def _copy_of(cls: type, ctrl: VirtualDecompositionController, **params
             ) -> VirtualDecompositionController:
    """A ``cls`` with ``ctrl``'s parameters (some replaced) and its estimates of now."""
    new = cls(ctrl.system, dataclasses.replace(ctrl.params, **params))
    if not params:
        new.theta_hat[:] = ctrl.theta_hat
    new.xi[:] = ctrl.xi
    return new


def trick_table(settle_s: float, repeats: int, number: int) -> tuple[str, list[float]]:
    """Markdown table: each trick's saving [us] and share of its VD step and of one
    scheme-2 control step (negative: the trick costs time), medians of the per-round values,
    and all the samples (for the finiteness check)."""
    run, m = settle(SCHEME2, settle_s)
    loop = run.simulator.controller
    vd, dt = loop.motion, loop.period
    ref = MotionReference(loop.q_r.copy(), loop.zeta_r.copy(), loop.zeta_r_dot.copy())
    ctrls = {"restoring": _copy_of(VirtualDecompositionController, vd),
             "restoring, cross products": _copy_of(RestoringCrossProducts, vd),
             "full": _copy_of(VirtualDecompositionController, vd, regressor="full"),
             "full, three calls": _copy_of(FullThreeCrossProducts, vd, regressor="full")}
    cases = {name: (lambda c=c: c.compute(m, ref, dt)) for name, c in ctrls.items()}
    cases["control"] = step_cases(run, m)["control"]
    t = interleaved(cases, number, repeats)
    rows = []
    for label, with_trick, without in [
            ("restoring regressor by cross products, Y' not formed",
             "restoring, cross products", "restoring"),
            ("full regressor: 3 cross products in 1 call (stacked)", "full",
             "full, three calls")]:
        saved = [b - a for a, b in zip(t[with_trick], t[without], strict=True)]
        # one control step with this VD step in it (the run's loop uses the restoring one)
        control = [c - r + a for c, r, a in zip(t["control"], t["restoring"], t[with_trick],
                                                strict=True)]
        rows.append(f"| {label} | {Stats.of(t[with_trick]).us()} | {Stats.of(t[without]).us()} "
                    f"| {np.median(saved) * 1e6:+.1f} "
                    f"| {100 * np.median(np.divide(saved, t[with_trick])):+.1f} % "
                    f"| {100 * np.median(np.divide(saved, control)):+.1f} % |")
    head = (f"Scheme 2 at t = {m.t:g} s; one control step (loop + allocation): "
            f"{Stats.of(t['control']).us()} us.\n\n"
            "| trick | VD step with it [us] | without [us] | saved [us] | saved / VD step "
            "| saved / control step |\n| --- | --- | --- | --- | --- | --- |\n")
    return head + "\n".join(rows), [x for v in t.values() for x in v]


def _time(ctrl, m, ref, repeats: int, number: int) -> tuple[float, float, float]:
    ctrl.compute(m, ref, 0.005)  # warm up (first-call allocations)
    times = np.array(timeit.repeat(lambda: ctrl.compute(m, ref, 0.005), number=number,
                                   repeat=repeats)) / number * 1e6
    return float(np.median(times)), float(times.min()), float(times.max())


def _fmt(t: tuple[float, float, float]) -> str:
    return f"{t[0]:.1f} ({t[1]:.1f}-{t[2]:.1f})"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="run everything once")
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--number", type=int, default=500, help="calls per repeat")
    parser.add_argument("--joints", type=int, nargs="+", default=list(JOINTS),
                        help="chain sizes n (default: 3 6 12 24)")
    parser.add_argument("--settle", type=float, default=4.0,
                        help="simulated seconds of scheme 2 before timing the tricks [s]")
    args = parser.parse_args(argv)
    repeats, number = (1, 1) if args.quick else (args.repeats, args.number)
    settle_s = 0.1 if args.quick else args.settle
    rng = np.random.default_rng(0)

    print(f"# bench_motion: {repeats} repeats x {number} calls; Python "
          f"{platform.python_version()}, Pinocchio {pin.__version__}, NumPy {np.__version__}")
    print("\n## Case study (9 dof), one control step [us]: median (min-max)\n")
    print("| controller | time [us] |")
    print("| --- | --- |")
    paper = uvms_pin.load_system(ROOT / "configs" / "paper_case_study.yaml")
    m, ref = _case(paper, rng)
    for label, name, params in [
            ("virtual_decomposition (restoring, 16 parameters)", "virtual_decomposition", {}),
            ("virtual_decomposition + integral_gain", "virtual_decomposition",
             {"integral_gain": 100.0}),
            ("virtual_decomposition (full, 248 parameters)", "virtual_decomposition",
             {"regressor": "full"}),
            ("sliding_mode", "sliding_mode", {}),
            ("model_based_sliding_mode", "model_based_sliding_mode", {})]:
        ctrl = make_motion_controller(paper, name, params)
        print(f"| {label} | {_fmt(_time(ctrl, m, ref, repeats, number))} |")
    print(f"| dense joint-space adaptive (eq. 8) | "
          f"{_fmt(_time(DenseAdaptive(paper), m, ref, repeats, number))} |")

    print("\n## Planar chains: one step [us] against the number of joints n\n")
    print("| n | VD restoring | VD full | dense (eq. 8) | dense / VD restoring |")
    print("| --- | --- | --- | --- | --- |")
    rows = {"VD restoring": [], "VD full": [], "dense": []}
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.joints:
            path = Path(tmp) / f"chain{n}.urdf"
            path.write_text(chain_urdf(n))
            system = uvms_pin.load_system({"name": f"chain{n}", "system": {
                "vehicle": {"urdf": str(path)}, "end_effector": "end_effector"}})
            m, ref = _case(system, rng)
            t_r = _time(make_motion_controller(system, "virtual_decomposition"), m, ref,
                        repeats, number)
            t_f = _time(make_motion_controller(system, "virtual_decomposition",
                                               {"regressor": "full"}), m, ref, repeats, number)
            t_d = _time(DenseAdaptive(system), m, ref, repeats, number)
            for key, t in zip(rows, (t_r, t_f, t_d), strict=True):
                rows[key].append(t[0])
            print(f"| {n} | {_fmt(t_r)} | {_fmt(t_f)} | {_fmt(t_d)} | {t_d[0] / t_r[0]:.2f} |")
    log_n = np.log(args.joints)
    print(f"\nFitted exponent k of t ~ n^k (n = {args.joints}; medians):")
    for key, t in rows.items():
        k = np.polyfit(log_n, np.log(t), 1)[0]
        print(f"- {key}: k = {k:.2f}")
    # the last step alone, where the constant per-call overhead matters least
    n0, n1 = args.joints[-2:]
    for key, t in rows.items():
        print(f"- {key}: t({n1}) / t({n0}) = {t[-1] / t[-2]:.2f} (linear: {n1 / n0:.0f}, "
              f"quadratic: {(n1 / n0) ** 2:.0f})")

    print("\n## VD speed tricks: with against without, one run, interleaved [us]\n")
    table, samples = trick_table(settle_s, repeats, number)
    print(table)
    return 0 if all(math.isfinite(v) for t in [*rows.values(), samples] for v in t) else 1


if __name__ == "__main__":
    raise SystemExit(main())
