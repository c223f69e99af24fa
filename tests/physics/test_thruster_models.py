"""The thruster models of uvms_pin.physics.thruster_models against their sources.

- ``t200``: Blue Robotics' "T200 Public Performance Data 10-20V (September 2019)", the
  shipped urdf/thrusters/t200_2019-09.csv, read here independently (csv module, kgf x
  9.80665); spot values from docs/research/issue25_sources.md, section 2.
- ``benzon2022``: von Benzon et al. (2022), J. Mar. Sci. Eng. 10(12) 1898: Eq. 18 by hand,
  Eq. 19 against its step response by partial fractions, and the BlueROV2 Heavy's Table 4
  speeds from its Table A1 damping (configs/bluerov2_heavy.yaml, read by yaml).
"""

from __future__ import annotations

import copy
import csv
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

import uvms_pin
from uvms_pin import validation
from uvms_pin.physics.benzon2022 import (
    BENZON2022_TABLE4_SPEEDS,
    Benzon2022,
    benzon2022_state_space,
    terminal_speed,
    terminal_speeds,
)
from uvms_pin.physics.t200 import T200, T200Table, t200_table
from uvms_pin.physics.thruster_base import FirstOrderLag, IdealThruster, expm
from uvms_pin.physics.thruster_models import ThrusterBank, model_from_config
from uvms_pin.sim.simulator import Controller

from ..conftest import CONFIGS, ROOT

TABLE = ROOT / "urdf" / "thrusters" / "t200_2019-09.csv"
G0 = 9.80665
#: the table's non-monotonic points: |thrust| falls, going outwards from 1500 us, onto
#: these PWMs (docs/research/issue25_sources.md, section 2)
NON_MONOTONIC = {10.0: [1700.0], 12.0: [1100.0, 1896.0], 14.0: [1900.0], 16.0: [],
                 18.0: [1128.0], 20.0: []}
#: the table's zero-thrust bands [us], inclusive (same source)
DEAD_BANDS = {10.0: (1460.0, 1540.0), 12.0: (1464.0, 1536.0), 14.0: (1468.0, 1532.0),
              16.0: (1472.0, 1528.0), 18.0: (1472.0, 1528.0), 20.0: (1476.0, 1528.0)}


def _read_table() -> dict[float, dict[str, np.ndarray]]:
    """voltage -> {pwm, force [N] = kgf x G0, current [A]}, rows in the file's order."""
    with TABLE.open(newline="") as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    out: dict[float, dict[str, list[float]]] = {}
    for r in rows:
        sheet = out.setdefault(float(r["voltage_V"]), {"pwm": [], "force": [], "current": []})
        sheet["pwm"].append(float(r["pwm_us"]))
        sheet["force"].append(float(r["force_kgf"]) * G0)
        sheet["current"].append(float(r["current_A"]))
    return {v: {k: np.array(x) for k, x in s.items()} for v, s in out.items()}


@pytest.fixture(scope="module")
def sheets():
    return _read_table()


@pytest.fixture(scope="module")
def table():
    return T200Table.load(TABLE)


# ---------------------------------------------------------------------------------- T200

def test_the_shipped_table_names_its_source(sheets):
    head = "".join(line for line in TABLE.read_text().splitlines(True) if line.startswith("#"))
    assert "T200-Public-Performance-Data-10-20V-September-2019.xlsx" in head
    assert "https://cad.bluerobotics.com/" in head and "2019-09" in head
    assert sorted(sheets) == [10.0, 12.0, 14.0, 16.0, 18.0, 20.0]
    for sheet in sheets.values():
        np.testing.assert_array_equal(sheet["pwm"], np.arange(1100.0, 1901.0, 4.0))
    # the shipped default is the same file
    assert Path(t200_table().source).resolve() == TABLE.resolve()


@pytest.mark.parametrize("voltage", [12.0, 16.0, 20.0])
def test_t200_reproduces_the_table_points(table, sheets, voltage):
    """Thrust and current at every one of the 201 PWM points, as published (to round-off
    of kgf x 9.80665), through the table and through the model in both command units."""
    s = sheets[voltage]
    np.testing.assert_allclose(table.thrust(s["pwm"], voltage), s["force"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(table.current(s["pwm"], voltage), s["current"], rtol=0,
                               atol=1e-12)
    pwm_model = T200(voltage)
    norm_model = T200(voltage, "normalized")
    np.testing.assert_allclose(pwm_model.thrust(s["pwm"]), s["force"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(norm_model.thrust((s["pwm"] - 1500) / 400), s["force"],
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(norm_model.current((s["pwm"] - 1500) / 400), s["current"],
                               rtol=0, atol=1e-12)


def test_t200_published_spot_values(table):
    """The research note's condensed table (N, A; two decimals)."""
    spots = {  # voltage: [(pwm, force N, current A)]
        12.0: [(1100, -28.48, 17.03), (1300, -10.01, 3.30), (1700, 12.54, 3.30),
               (1900, 36.42, 16.91)],
        16.0: [(1100, -39.91, 24.30), (1468, -0.36, 0.05), (1532, 0.40, 0.05),
               (1700, 17.88, 4.58), (1900, 51.44, 23.83)],
        20.0: [(1100, -49.38, 32.17), (1620, 8.01, 1.20), (1900, 65.92, 31.21)],
    }
    for voltage, points in spots.items():
        for pwm, force, current in points:
            assert table.thrust(pwm, voltage) == pytest.approx(force, abs=0.005)
            assert table.current(pwm, voltage) == pytest.approx(current, abs=0.005)


def test_t200_limits(table):
    """16 V: 51.44 N forward at 1900 us, 39.91 N reverse at 1100 us; where the table is not
    monotonic the limit is its extreme, not the end point (12 V reverse 28.60 N at 1104 us,
    14 V forward 44.39 N at 1896 us)."""
    assert table.max_forward(16.0) == pytest.approx(5.245 * G0, abs=1e-3)      # 51.44 N
    assert table.max_forward(16.0) == pytest.approx(51.44, abs=0.005)
    assert table.max_reverse(16.0) == pytest.approx(39.91, abs=0.005)
    assert table.max_forward(16.0) == table.thrust(1900, 16.0)
    assert table.max_reverse(16.0) == -table.thrust(1100, 16.0)
    assert table.max_reverse(12.0) == -table.thrust(1104, 12.0) == pytest.approx(28.60, abs=5e-3)
    assert table.max_forward(14.0) == table.thrust(1896, 14.0) == pytest.approx(44.39, abs=5e-3)
    model = T200(16.0)
    assert (model.max_forward(), model.max_reverse()) == (table.max_forward(16.0),
                                                          table.max_reverse(16.0))
    assert model.max_forward(20.0) == pytest.approx(65.92, abs=0.005)


@pytest.mark.parametrize("voltage", sorted(NON_MONOTONIC))
def test_t200_inverse_is_exact_at_the_table_points_and_monotone(table, sheets, voltage):
    """thrust_to_command(thrust(p)) = p at every table point but the dead band's (0 N ->
    1500 us) and the few where |thrust| falls going outwards: there it returns the first
    PWM from 1500 us outwards with that thrust, nearer neutral.  thrust(command(f)) = f for
    every reachable f, and the command rises with f."""
    s = sheets[voltage]
    pwm, force = s["pwm"], s["force"]
    command = table.thrust_to_command(force, voltage)
    low, high = DEAD_BANDS[voltage]
    band = (pwm >= low) & (pwm <= high)
    exceptions = np.isin(pwm, NON_MONOTONIC[voltage])
    np.testing.assert_array_equal(command[~band & ~exceptions], pwm[~band & ~exceptions])
    np.testing.assert_array_equal(command[band], 1500.0)
    for p, c in zip(pwm[exceptions], command[exceptions], strict=True):
        assert abs(c - 1500) < abs(p - 1500) - 3.0        # nearer neutral than the point
    np.testing.assert_allclose(table.thrust(command, voltage), force, rtol=0, atol=1e-12)
    # dense: exact round trip, monotone, limits
    f = np.linspace(-table.max_reverse(voltage), table.max_forward(voltage), 20001)
    c = table.thrust_to_command(f, voltage)
    assert np.all(np.diff(c) >= 0)
    np.testing.assert_allclose(table.thrust(c, voltage), f, rtol=0, atol=1e-12)
    assert table.thrust_to_command(1e3, voltage) == table.thrust_to_command(
        table.max_forward(voltage), voltage)
    assert table.thrust_to_command(-1e3, voltage) == table.thrust_to_command(
        -table.max_reverse(voltage), voltage)


@pytest.mark.parametrize("voltage", sorted(DEAD_BANDS))
def test_t200_dead_band(table, voltage):
    """Zero thrust (and current) over the table's band, thrust just outside it; the inverse
    maps 0 N to 1500 us and any thrust to outside the band."""
    low, high = DEAD_BANDS[voltage]
    model = T200(voltage)
    assert model.dead_band() == (low, high)
    assert T200(voltage, "normalized").dead_band() == ((low - 1500) / 400,
                                                           (high - 1500) / 400)
    inside = np.linspace(low, high, 101)
    np.testing.assert_array_equal(model.thrust(inside), 0.0)
    np.testing.assert_array_equal(model.current(inside), 0.0)
    assert model.thrust(low - 4) < 0 < model.thrust(high + 4)
    assert model.command(0.0) == 1500.0
    assert high < model.command(1e-6) < high + 4 and low - 4 < model.command(-1e-6) < low


@pytest.mark.parametrize("voltage", sorted(DEAD_BANDS))
def test_t200_forward_reverse_asymmetry(table, sheets, voltage):
    """Forward is the strong direction: the reverse limit is 75-79 % of the forward one
    (research note: 0.789 at 10 V down to 0.749 at 20 V), and past 100 us from neutral each
    forward point out-pushes its mirror reverse point."""
    ratio = table.max_reverse(voltage) / table.max_forward(voltage)
    assert 0.745 < ratio < 0.79
    s = sheets[voltage]
    ahead = s["force"][s["pwm"] >= 1600]
    astern = -s["force"][s["pwm"] <= 1400][::-1]
    assert np.all(ahead > astern)
    assert T200(16.0).thrust(1900) / -T200(16.0).thrust(1100) == pytest.approx(
        51.44 / 39.91, rel=1e-3)


def test_t200_interpolates_linearly_between_voltages(table, sheets):
    """At 17 V, every table point is the mean of 16 and 18 V (thrust and current); at
    15.5 V, 1/4 of 14 V and 3/4 of 16 V; between points, linear in PWM; the inverse is
    exact there too; no extrapolation beyond 10-20 V."""
    for voltage, lo, hi, a in ((17.0, 16.0, 18.0, 0.5), (15.5, 14.0, 16.0, 0.75),
                               (10.5, 10.0, 12.0, 0.25)):
        for key, fn in (("force", table.thrust), ("current", table.current)):
            expect = (1 - a) * sheets[lo][key] + a * sheets[hi][key]
            np.testing.assert_allclose(fn(sheets[lo]["pwm"], voltage), expect, rtol=0,
                                       atol=1e-12)
        f = np.linspace(-table.max_reverse(voltage), table.max_forward(voltage), 5001)
        c = table.thrust_to_command(f, voltage)
        assert np.all(np.diff(c) >= 0)
        np.testing.assert_allclose(table.thrust(c, voltage), f, rtol=0, atol=1e-12)
    midway = table.thrust(1702.0, 16.0)
    assert midway == pytest.approx(0.5 * (table.thrust(1700.0, 16.0)
                                          + table.thrust(1704.0, 16.0)), abs=1e-12)
    assert (table.max_forward(16.0) < table.max_forward(17.0) < table.max_forward(18.0))
    for bad in (9.99, 20.01):
        with pytest.raises(ValueError, match="outside the table"):
            table.curve(bad)
        with pytest.raises(ValueError, match="outside the table"):
            T200(bad)


def test_t200_normalized_command_maps_linearly_to_pwm():
    pwm, norm = T200(16.0), T200(16.0, "normalized")
    for u in (-1.0, -0.5, -0.07, 0.0, 0.07, 0.25, 1.0):
        assert norm.thrust(u) == pwm.thrust(1500 + 400 * u)
    assert norm.thrust(2.0) == pwm.thrust(1900) and norm.thrust(-2.0) == pwm.thrust(1100)
    assert norm.command(51.0) == pytest.approx((pwm.command(51.0) - 1500) / 400, abs=1e-15)
    assert (pwm.unit, norm.unit, pwm.neutral, norm.neutral) == ("us", "1", 1500.0, 0.0)
    with pytest.raises(ValueError, match="command_unit"):
        T200(16.0, "us")


# ------------------------------------------------------------- von Benzon et al. (2022)

def test_benzon2022_polynomial_by_hand():
    """Eq. 18, F(V) = -140.3 V^9 + 389.9 V^7 - 404.1 V^5 + 176.0 V^3 + 8.9 V."""
    model = Benzon2022()
    half = (-140.3 / 512 + 389.9 / 128 - 404.1 / 32 + 176.0 / 8 + 8.9 / 2)    # 16.5939453125
    assert half == pytest.approx(16.5939453125, abs=1e-12)
    assert model.thrust(0.5) == pytest.approx(half, abs=1e-12)
    assert model.thrust(1.0) == pytest.approx(-140.3 + 389.9 - 404.1 + 176.0 + 8.9, abs=1e-12)
    assert model.thrust(1.0) == pytest.approx(30.4, abs=1e-12) == model.full_input_thrust
    assert model.thrust(-0.5) == -model.thrust(0.5)                           # odd: symmetric
    # the research note's values (computed there from the same coefficients)
    for v, f in ((0.2, 3.06), (0.4, 11.29), (0.6, 21.43), (0.8, 27.75)):
        assert model.thrust(v) == pytest.approx(f, abs=0.005)
    assert model.thrust(1.5) == model.thrust(1.0)                             # input clipped
    assert model.current(0.5) != model.current(0.5)                          # NaN: none


def test_benzon2022_peaks_before_full_input_and_its_inverse_is_the_first_crossing():
    """dF/dV(1) = 8.9 + 3 (176) - 5 (404.1) + 7 (389.9) - 9 (140.3) = -17 N: F peaks at
    V* = 0.97166 with 30.62 N, inside [-1, 1].  So the limits are 30.62 N both ways, and the
    inverse returns the least |V| (F(1) = 30.4 N is first reached at V = 0.9375)."""
    model = Benzon2022()
    slope_at_one = 8.9 + 3 * 176.0 - 5 * 404.1 + 7 * 389.9 - 9 * 140.3
    assert slope_at_one == pytest.approx(-17.0, abs=1e-9)
    v_star = model.peak_input
    assert v_star == pytest.approx(0.97166, abs=1e-5)
    v = np.linspace(0.0, 1.0, 100001)
    f = model.thrust(v)
    assert np.all(np.diff(f[v <= v_star]) > 0) and np.all(np.diff(f[v > v_star]) < 0)
    assert model.max_forward() == model.max_reverse() >= f.max()
    assert model.max_forward() == pytest.approx(f.max(), abs=1e-7)          # grid 1e-5
    assert model.max_forward() == pytest.approx(30.62, abs=0.005)
    # inverse: exact, monotone, odd, within [-V*, V*]
    thrust = np.linspace(-model.max_forward(), model.max_forward(), 40001)
    command = model.command(thrust)
    assert np.all(np.diff(command) > 0)
    np.testing.assert_allclose(model.thrust(command), thrust, rtol=0, atol=1e-11)
    np.testing.assert_array_equal(model.command(-thrust), -command)
    assert model.command(0.0) == 0.0 and model.command(1e3) == v_star
    assert model.command(30.4) == pytest.approx(0.9375, abs=1e-3)
    assert model.command(model.thrust(0.5)) == pytest.approx(0.5, abs=1e-14)


def test_expm_against_eigen_decomposition_and_closed_forms(rng):
    """The [6/6] Pade scaling-and-squaring exponential, against V e^(L t) V^-1 (Eq. 19's
    system, whose eigenvalues are distinct), a rotation, a Jordan block and random
    matrices spanning 1e-3..1e3 in norm."""
    A, _, _ = benzon2022_state_space()
    lam, V = np.linalg.eig(A)
    for dt in (1e-5, 1e-3, 5e-3, 0.02, 0.1, 1.0):
        exact = (V @ np.diag(np.exp(lam * dt)) @ np.linalg.inv(V)).real
        np.testing.assert_allclose(expm(A * dt), exact, rtol=1e-11, atol=1e-13)
    w = 2.0
    rot = expm(np.array([[0.0, -w], [w, 0.0]]))
    np.testing.assert_allclose(rot, [[math.cos(w), -math.sin(w)], [math.sin(w), math.cos(w)]],
                               rtol=0, atol=1e-15)
    jordan = expm(np.array([[-3.0, 1.0], [0.0, -3.0]]))
    np.testing.assert_allclose(jordan, math.exp(-3) * np.array([[1.0, 1.0], [0.0, 1.0]]),
                               rtol=1e-14)
    np.testing.assert_array_equal(expm(np.zeros((3, 3))), np.eye(3))
    for scale in (1e-3, 1.0, 30.0):
        M = rng.normal(size=(4, 4)) * scale / 4
        lam, V = np.linalg.eig(M)
        exact = (V @ np.diag(np.exp(lam)) @ np.linalg.inv(V)).real
        np.testing.assert_allclose(expm(M), exact, rtol=1e-10,
                                   atol=1e-12 * np.abs(exact).max())


def _eq19_step_response(t: np.ndarray) -> np.ndarray:
    """The unit-step response of Eq. 19 by partial fractions, from the printed
    coefficients: y(t) = K(0) + sum_i N(p_i) / (p_i D'(p_i)) e^(p_i t)."""
    num = np.array([6136.0, 108700.0])
    den = np.array([1.0, 89.0, 9258.0, 108700.0])
    poles = np.roots(den)
    y = np.full(t.shape, np.polyval(num, 0.0) / np.polyval(den, 0.0), dtype=complex)
    for p in poles:
        y += np.polyval(num, p) / (p * np.polyval(np.polyder(den), p)) * np.exp(p * t)
    return y.real


def test_eq19_realisation_is_the_papers_transfer_function():
    """C (sI - A)^-1 B = (6136 s + 108700) / (s^3 + 89 s^2 + 9258 s + 108700) at several s,
    and the DC gain is 1."""
    A, B, C = benzon2022_state_space()
    for s in (0.0, 1.0, 13.0, 90j, 10.0 + 50j, 1e3):
        k = C @ np.linalg.solve(s * np.eye(3) - A, B)
        expect = (6136 * s + 108700) / (s ** 3 + 89 * s ** 2 + 9258 * s + 108700)
        assert k == pytest.approx(expect, rel=1e-13, abs=1e-16)


@pytest.mark.parametrize("dt", [1e-4, 1e-3, 5e-3])
def test_benzon2022_dynamics_step_exactly(dt):
    """A held unit input, stepped by the zero-order-hold matrices, lands on the continuous
    step response at every step end (to round-off); the response reaches 1 - 1/e at
    ~20 ms (the research note: 0.63 at 20 ms), dips to 0.85 at 75 ms and settles at 1 (DC
    gain 1).  Two thrusters, two inputs, at once."""
    lag = Benzon2022().dynamics(2)
    n = round(0.5 / dt)
    out = np.empty((n, 2))
    for k in range(n):
        out[k] = lag.step(np.array([1.0, -30.4]), dt)
    t = dt * np.arange(1, n + 1)
    y = _eq19_step_response(t)
    np.testing.assert_allclose(out[:, 0], y, rtol=0, atol=1e-12)
    np.testing.assert_allclose(out[:, 1], -30.4 * y, rtol=0, atol=30.4e-12)
    assert out[-1, 0] == pytest.approx(1.0, abs=2e-3)          # 0.5 s: 0.9985
    lag.reset()
    np.testing.assert_array_equal(lag.thrust, 0.0)
    np.testing.assert_array_equal(lag.state, 0.0)


def test_benzon2022_step_response_landmarks():
    """The continuous step response (partial fractions): the 63 % time by bisection, the
    dip and the settling, and its DC gain; and a fine RK4 of the companion form of the
    printed K(s), as a second independent check of the discrete step."""
    lo, hi = 0.005, 0.04
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _eq19_step_response(np.array([mid]))[0] < 1 - 1 / math.e else (
            lo, mid)
    t63 = 0.5 * (lo + hi)
    assert 0.018 < t63 < 0.021, t63                         # ~19.9 ms
    y = _eq19_step_response(np.array([0.010, 0.040, 0.075, 0.1, 0.2, 0.3, 5.0]))
    np.testing.assert_allclose(y, [0.23, 1.00, 0.85, 0.92, 0.98, 0.994, 1.0], atol=0.006)
    # RK4 of x''' = u - a2 x'' - a1 x' - a0 x, y = b0 x + b1 x' (controllable canonical form)
    h, n = 1e-5, 10000
    x = np.zeros(3)
    f = lambda x: np.array([x[1], x[2], 1.0 - 89.0 * x[2] - 9258.0 * x[1] - 108700.0 * x[0]])  # noqa: E731
    for _ in range(n):
        k1 = f(x)
        k2 = f(x + 0.5 * h * k1)
        k3 = f(x + 0.5 * h * k2)
        k4 = f(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    lag = Benzon2022().dynamics(1)
    for _ in range(10):
        lag.step(np.array([1.0]), 0.01)
    assert lag.thrust[0] == pytest.approx(108700.0 * x[0] + 6136.0 * x[1], abs=1e-9)


def test_first_order_lag_steps_exactly():
    lag = FirstOrderLag([0.1, 0.0])
    for _ in range(3):
        lag.step(np.array([10.0, 10.0]), 0.05)
    assert lag.thrust[0] == pytest.approx(10.0 * (1 - math.exp(-1.5)), rel=1e-14)
    assert lag.thrust[1] == 10.0


# ------------------------------------------------------------------------ the bank

def test_bank_commands_limits_and_dynamics():
    """Mixed models: each thruster's limits are its model's, capped by the config's; the
    commands are in each model's unit; the static thrust is the allocator's to round-off."""
    ideal = IdealThruster(50.0, 40.0, 0.1)
    models = [T200(16.0), T200(16.0), Benzon2022(), ideal, T200(12.0, "normalized")]
    bank = ThrusterBank(models, caps=[(500, 500), (45.0, 500), (500, 500), (500, 500),
                                         (500, 500)])
    np.testing.assert_allclose(bank.max_forward, [51.43622, 45.0, 30.62175, 50.0, 36.42349],
                               atol=1e-5)
    np.testing.assert_allclose(bank.max_reverse, [39.90793, 39.90793, 30.62175, 40.0,
                                                  28.60205], atol=1e-5)
    assert bank.has_dynamics
    np.testing.assert_array_equal(bank.command, [1500.0, 1500.0, 0.0, 0.0, 0.0])
    wanted = np.array([51.43622248275, 60.0, -10.0, 20.0, -1.0])
    bank.set_thrust(wanted)
    np.testing.assert_allclose(bank.target, [51.43622248275, 45.0, -10.0, 20.0, -1.0],
                               rtol=0, atol=1e-12)
    assert bank.command[0] == 1900.0 and 1800 < bank.command[1] < 1900
    assert -0.5 < bank.command[2] < 0 and bank.command[3] == 20.0
    assert -0.25 < bank.command[4] < -0.09
    assert bank.current[0] == pytest.approx(23.83) and np.isnan(bank.current[2:4]).all()
    thrust = bank.step(0.01).copy()
    assert thrust[0] == bank.target[0]                # the T200s here have no lag
    assert thrust[3] == pytest.approx(20.0 * (1 - math.exp(-0.1)), rel=1e-13)
    assert -10.0 < thrust[2] < 0
    bank.reset()
    np.testing.assert_array_equal(bank.thrust, 0.0)
    static = ThrusterBank([T200(16.0)] * 3)
    assert not static.has_dynamics
    static.set_thrust(np.array([10.0, -10.0, 0.0]))
    np.testing.assert_allclose(static.thrust, [10.0, -10.0, 0.0], rtol=0, atol=1e-13)


# ------------------------------------------------- the BlueROV2 Heavy's Table 4 speeds

def _table_a1_damping() -> tuple[list[float], list[float]]:
    """Linear and quadratic damping of configs/bluerov2_heavy.yaml (the paper's Table A1)."""
    raw = yaml.safe_load((CONFIGS / "bluerov2_heavy.yaml").read_text())
    vehicle = raw["system"]["hydrodynamics"]["links"]["vehicle"]
    return vehicle["linear_damping"], vehicle["quadratic_damping"]


def test_terminal_speeds_match_table4():
    """With the config's Table A1 damping and F(1) = 30.4 N per thruster: surge 0.734, sway
    0.629, heave 0.718 m/s against Table 4's 0.72, 0.63, 0.71 m/s (within 3 %; +1.9, -0.1,
    +1.1 %).  At the model's peak, 30.62 N, still within 3 % (+2.3, +0.3, +1.5 %)."""
    linear, quadratic = _table_a1_damping()
    assert linear[:3] == [13.7, 0.0, 33.0] and quadratic[:3] == [141.0, 217.0, 190.0]
    for thrust in (Benzon2022().thrust(1.0), Benzon2022().max_forward()):
        speeds = terminal_speeds(linear, quadratic, thrust)
        for axis, published in BENZON2022_TABLE4_SPEEDS.items():
            assert speeds[axis] == pytest.approx(published, rel=0.03), (axis, thrust, speeds)
    speeds = terminal_speeds(linear, quadratic, 30.4)
    for k, (axis, force) in enumerate((("surge", 4 * 30.4 / math.sqrt(2)),
                                       ("sway", 4 * 30.4 / math.sqrt(2)),
                                       ("heave", 4 * 30.4))):
        v = speeds[axis]
        assert linear[k] * v + quadratic[k] * v * v == pytest.approx(force, rel=1e-14)
    assert speeds == pytest.approx({"surge": 0.73384, "sway": 0.62948, "heave": 0.71786},
                                   abs=1e-5)
    assert terminal_speed(0.0, 0.0, 0.0) == 0.0
    assert terminal_speed(10.0, 0.0, 5.0) == 0.5


class _Push(validation._AxisPush, Controller):
    """uvms_pin.validation's one-axis push (attitude held) as a Simulator controller."""


def test_benzon2022_terminal_speeds_simulated():
    """The BlueROV2 Heavy with eight benzon2022 thrusters, pushed
    at 99.9 % of its capacity on one axis (the QP's limits are the model's 30.62 N; at 100 %
    the heave's roll and pitch residuals saturate it).  The simulated terminal speeds equal
    the analytic ones at that force to 1e-3 (heave with the net weight W - B = 0.98 N, which
    helps the dive), and Table 4's within 3 %.  Measured:
    surge 0.7363, sway 0.6315, heave 0.7235 m/s (Table 4: 0.72, 0.63, 0.71)."""
    raw = copy.deepcopy(dict(uvms_pin.load_config(CONFIGS / "bluerov2_heavy.yaml").raw))
    raw.pop("open_loop")
    raw["initial_state"]["attitude_deg"] = [0.0, 0.0, 0.0]
    for t in raw["system"]["actuators"]["thrusters"]:
        for key in ("max_thrust", "max_reverse_thrust"):
            t.pop(key, None)
        t.update(model="benzon2022", time_constant=0.0)
    system = uvms_pin.load_system(uvms_pin.load_config(raw, base_dir=CONFIGS))
    peak = Benzon2022().max_forward()
    limits = system.config.system.actuators.thrusters
    assert [model_from_config(t) for t in limits] == [Benzon2022()] * 8
    linear, quadratic = _table_a1_damping()
    net_weight = 13.5 * 9.82 - 1000.0 * 9.82 * 0.0134
    for axis, name, total in ((0, "surge", 4 * peak / math.sqrt(2)),
                              (1, "sway", 4 * peak / math.sqrt(2)), (2, "heave", 4 * peak)):
        force = 0.999 * total
        result = uvms_pin.simulate(system, _Push(axis, force), duration=10.0)
        late = result.t >= 7.0
        assert np.degrees(np.abs(result.eta[:, 3:6])).max() < 1.0
        assert result.thrust_saturated[late].max() == 0
        simulated = result.nu[late, axis].mean()
        extra = net_weight if axis == 2 else 0.0
        predicted = terminal_speed(linear[axis], quadratic[axis], force + extra)
        assert simulated == pytest.approx(predicted, rel=1e-3), (name, simulated, predicted)
        assert simulated == pytest.approx(BENZON2022_TABLE4_SPEEDS[name], rel=0.03)
