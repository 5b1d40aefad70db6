"""Stall detection and escape (ergoloc.world.escape) on a robot blocked by a wall."""

import numpy as np
import pytest

from ergoloc.world.escape import EscapeSettings, EscapingRobot, longest_stall
from ergoloc.world.robot import Observation, RobotDescription

WALL = 0.5
DT = 0.05


class WalledIntegrator:
    """A planar double (or single) integrator that a wall at x = WALL stops dead."""

    description = RobotDescription(n_control=2)

    def __init__(self, order: int = 2, ceiling: float = np.inf):
        self.order = order
        self.ceiling = ceiling  # a second wall, at y = ceiling
        self.commands: list[np.ndarray] = []

    def reset(self, seed=None):
        self.t, self.p, self.v = 0.0, np.array([0.3, 0.5]), np.zeros(2)
        return self._obs()

    def step(self, u, duration):
        u = np.asarray(u, dtype=float)
        self.commands.append(u.copy())
        if self.order == 2:
            self.v = self.v + u * duration
        else:
            self.v = u.copy()
        self.p = self.p + self.v * duration
        if self.p[0] > WALL:
            self.p[0], self.v[0] = WALL, min(self.v[0], 0.0)
        if self.p[1] > self.ceiling:
            self.p[1], self.v[1] = self.ceiling, min(self.v[1], 0.0)
        self.t += duration
        return self._obs()

    def close(self):
        pass

    def _obs(self):
        state = np.r_[self.p, self.v] if self.order == 2 else self.p.copy()
        return Observation(t=self.t, state=state, position=self.p.copy(),
                           sample_t=np.array([self.t]), sample_positions=self.p[None].copy(),
                           sample_readings=np.array([int(self.p[0] >= WALL)]))


def _push(robot, u, seconds):
    obs = robot.reset()
    rows = [(obs.t, obs.position)]
    for _ in range(round(seconds / DT)):
        obs = robot.step(u, DT)
        rows.append((obs.t, obs.position))
    t = np.array([r[0] for r in rows])
    return obs, t, np.array([r[1] for r in rows])


def test_a_robot_pushing_into_a_wall_stays_stuck_without_the_wrapper():
    _, t, p = _push(WalledIntegrator(), np.array([1.0, 0.0]), 20.0)
    assert longest_stall(t, p, 0.03) > 19.0


@pytest.mark.parametrize("order", [1, 2])
def test_the_wrapper_backs_away_along_the_normal_and_slides(order):
    inner = WalledIntegrator(order)
    robot = EscapingRobot(inner, u_max=1.0)
    obs, t, p = _push(robot, np.array([1.0, 0.0]), 20.0)
    settings = robot.settings
    assert obs.info["escapes"] >= 1
    # Backed away from the wall by most of the backoff, and slid along it.
    assert p[:, 0].min() < WALL - 0.5 * settings.backoff
    assert np.ptp(p[:, 1]) > 0.5 * settings.slide
    # The escape commands stay within the bound and point away from the wall at first.
    commands = np.array(inner.commands)
    assert np.abs(commands).max() <= 1.0 + 1e-12
    assert (commands[:, 0] < 0).any()
    assert longest_stall(t, p, 0.03) < 5.0


class JostledIntegrator(WalledIntegrator):
    """Wedged in a pocket barely wider than itself: whatever it is told, it rattles 2.4 cm
    to and fro between the pocket's walls, until an escape starts."""

    def __init__(self):
        super().__init__(order=1)
        self.free = False

    def step(self, u, duration):
        if self.free:
            return super().step(u, duration)
        self.commands.append(np.asarray(u, dtype=float).copy())
        self.t += duration
        self.p = np.array([0.4 + 0.012 * np.sign(np.sin(2 * np.pi * self.t / 0.8)), 0.5])
        return self._obs()


def _escaping_steps(robot, u, seconds):
    """After each step of ``seconds`` pushing with ``u``: whether it is escaping, and where."""
    robot.reset()
    steps = [robot.step(u, DT) for _ in range(round(seconds / DT))]
    return [o.info["escaping"] for o in steps], np.array([o.position for o in steps])


def test_a_robot_rattling_in_a_pocket_is_caught_by_the_slow_test():
    # It leaves 2 cm within every 1 s window, so only the slow test (3 cm in 3 s) sees it.
    fast_only = EscapeSettings(slow_window=1.0, slow_radius=0.02)
    robot = EscapingRobot(JostledIntegrator(), u_max=1.0, settings=fast_only)
    assert not any(_escaping_steps(robot, np.array([1.0, 0.0]), 10.0)[0])
    robot = EscapingRobot(JostledIntegrator(), u_max=1.0)
    escaping, _ = _escaping_steps(robot, np.array([1.0, 0.0]), 10.0)
    first = escaping.index(True) * DT
    assert robot.settings.slow_window <= first + DT < robot.settings.slow_window + 0.2


@pytest.mark.parametrize("order", [1, 2])
def test_a_blocked_slide_goes_back_the_way_it_came_within_its_timeout(order):
    # The slide along the wall (towards +y) meets a second wall 1 cm on.
    inner = WalledIntegrator(order, ceiling=0.51)
    robot = EscapingRobot(inner, u_max=1.0)
    escaping, p = _escaping_steps(robot, np.array([1.0, 0.0]), 12.0)
    assert robot.escapes >= 1
    # The first escape (it starts after step `start` and steers the next `length` steps):
    # back away from x = WALL, then the slide, reversed to -y once blocked.
    start = escaping.index(True)
    length = escaping[start:].index(False)
    assert length * DT <= 2 * robot.settings.leg_timeout + DT
    assert inner.commands[start + 1][0] < 0
    during = p[start:start + length + 1]
    assert during[:, 0].min() < WALL - 0.5 * robot.settings.backoff
    blocked = int(np.argmax(during[:, 1] >= 0.51 - 1e-9))
    assert blocked > 0 and during[blocked:, 1].min() < 0.5 - 0.02


def test_the_backing_away_goes_the_way_the_robot_came():
    # Along the wall (up, at x = 0.49) for 2 s, then pushing into it: the escape heads back
    # down the free path, not along the normal (-x), which in a pocket may meet a wall.
    inner = WalledIntegrator(order=1)
    robot = EscapingRobot(inner, u_max=1.0)
    robot.reset()
    inner.p = np.array([0.49, 0.3])
    for _ in range(40):
        robot.step(np.array([0.0, 0.1]), DT)
    steps = [robot.step(np.array([1.0, 0.0]), DT).info["escaping"] for _ in range(40)]
    start = steps.index(True)
    first = inner.commands[40 + start + 1]
    assert first[1] < 0 and abs(first[1]) > 5 * abs(first[0])


def test_a_robot_told_to_stay_is_not_stalled():
    robot = EscapingRobot(WalledIntegrator(), u_max=1.0)
    obs, _, _ = _push(robot, np.zeros(2), 10.0)
    assert obs.info == {"escapes": 0, "escaping": False}


def test_reset_forgets_escapes_and_step_needs_reset():
    robot = EscapingRobot(WalledIntegrator(), u_max=1.0)
    with pytest.raises(ValueError, match="reset"):
        robot.step(np.zeros(2), DT)
    obs, _, _ = _push(robot, np.array([1.0, 0.0]), 10.0)
    assert obs.info["escapes"] >= 1
    assert robot.reset().info["escapes"] == 0


def test_escapes_repeat_bit_for_bit():
    runs = [_push(EscapingRobot(WalledIntegrator(), u_max=1.0), np.array([1.0, 0.3]), 15.0)[2]
            for _ in range(2)]
    np.testing.assert_array_equal(runs[0], runs[1])


@pytest.mark.parametrize("field, value", [("window", 0.0), ("radius", -1.0),
                                          ("min_effort", 1.5), ("backoff", float("nan")),
                                          ("gains", (1.0, -1.0)), ("blocked_time", 0.0),
                                          ("slow_window", 0.5), ("slow_radius", 0.01),
                                          ("slow_window", float("inf"))])
def test_settings_refuse_bad_values_naming_the_field(field, value):
    with pytest.raises(ValueError, match=rf"^escape\.{field}: (every entry )?must"):
        EscapeSettings(**{field: value})


def test_longest_stall_counts_gaps_until_the_robot_is_far():
    t = np.array([0.0, 1.0, 7.0, 7.1, 8.0])
    p = np.array([[0.0, 0.0], [0.01, 0.0], [0.02, 0.0], [0.2, 0.0], [0.4, 0.0]])
    # Within 3 cm of the first sample until the sample at 7.1 s.
    assert longest_stall(t, p, 0.03) == pytest.approx(7.1)
    # The last sample stays until the end of the run.
    assert longest_stall(t, p, 0.03, t_end=20.0) == pytest.approx(12.0)
    assert longest_stall(np.zeros(0), np.zeros((0, 2)), 0.03) == 0.0


def test_solid_mask_marks_the_side_the_robot_came_against():
    from ergoloc.world.solid import solid_mask

    # Free readings moving +x, then a contact at x = 0.5: solid lies at x > 0.5 only.
    positions = np.array([[0.3, 0.5], [0.4, 0.5], [0.5, 0.5]])
    points = np.array([[0.56, 0.5], [0.52, 0.5], [0.44, 0.5], [0.56, 0.6]])
    mask = solid_mask(points, positions, [0, 0, 1], depth=0.07, gap=0.02)
    np.testing.assert_array_equal(mask, [True, False, False, False])
    # Without a contact, or with a contact reached by no free step, nothing is solid.
    assert not solid_mask(points, positions, [0, 0, 0], 0.07, 0.02).any()
    assert not solid_mask(points, positions[[2, 2]], [0, 1], 0.07, 0.02).any()
    with pytest.raises(ValueError, match="^depth: must be > 0"):
        solid_mask(points, positions, [0, 0, 1], depth=0.0, gap=0.02)
