"""Every way out of a hardware step or run ends with a stop command (fake clock and transport)."""

import math
import signal
import threading

import numpy as np
import pytest
from test_hardware_safety import make

from ergoloc.world.hardware.safety import StepWatchdog, exit_on_terminate
from ergoloc.world.robot import RobotError


def driving(**kwargs):
    """A robot that has been driving for a step, its transport and clock."""
    robot, transport, clock = make(**kwargs)
    robot.reset()
    robot.step(np.array([1.0, 0.0]), 0.2)
    assert transport.received[-1] == "velocity" and transport.v[0] > 0
    return robot, transport, clock


def raise_during_step(clock, error, after=0.05):
    """Make the clock raise ``error`` once, ``after`` seconds into the next sleep."""
    start = clock.t
    fired = []

    def hook(t, dt):
        if not fired and t - start >= after:
            fired.append(t)
            raise error

    clock.hooks.append(hook)


def test_exception_during_a_step_stops():
    robot, transport, clock = driving()
    raise_during_step(clock, RuntimeError("tracker thread died"))
    with pytest.raises(RuntimeError, match="tracker thread died"):
        robot.step(np.array([1.0, 0.0]), 0.2)
    assert transport.received[-1] == "stop" and not transport.v.any()
    with pytest.raises(RobotError, match="earlier error"):
        robot.step(np.zeros(2), 0.1)


def test_keyboard_interrupt_during_a_step_stops():
    robot, transport, clock = driving()
    raise_during_step(clock, KeyboardInterrupt())
    with pytest.raises(KeyboardInterrupt):
        robot.step(np.array([1.0, 0.0]), 0.2)
    assert transport.received[-1] == "stop" and not transport.v.any()


def test_sigterm_during_a_step_stops():
    robot, transport, clock = driving()
    start, sent = clock.t, []

    def terminate(t, dt):
        if not sent and t - start > 0.05:
            sent.append(t)
            signal.raise_signal(signal.SIGTERM)

    clock.hooks.append(terminate)
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(SystemExit) as exc, exit_on_terminate():
        robot.step(np.array([1.0, 0.0]), 0.2)
    assert exc.value.code == 128 + signal.SIGTERM
    assert transport.received[-1] == "stop" and not transport.v.any()
    assert signal.getsignal(signal.SIGTERM) is before


def test_rejected_command_stops_instead_of_driving_on():
    robot, transport, clock = driving()
    x = transport.true[0]
    with pytest.raises(ValueError, match="u_max"):
        robot.step(np.array([5.0, 0.0]), 0.2)
    assert transport.received[-1] == "stop"
    clock.advance(1.0)
    assert transport.true[0] == pytest.approx(x, abs=1e-9)
    robot.step(np.zeros(2), 0.1)  # a rejected command leaves the robot usable


def test_lost_connection_stops():
    robot, transport, clock = driving()
    transport.link_up = False
    with pytest.raises(RobotError, match="lost connection; stop commanded"):
        robot.step(np.array([1.0, 0.0]), 0.2)
    assert transport.received[-1] == "stop"


def test_lost_pose_stops_and_the_run_fails_after_resume_timeout():
    robot, transport, clock = driving(safety={"pose_timeout": 0.2, "resume_timeout": 0.5})
    transport.poses_until = clock.t
    with pytest.raises(RobotError, match=r"stale pose: none for 0\.7\d* s.*stop commanded$"):
        for _ in range(20):
            robot.step(np.array([1.0, 0.0]), 0.1)
    assert transport.received[-1] == "stop" and not transport.v.any()


def test_short_outage_stops_then_resumes():
    robot, transport, clock = driving(safety={"pose_timeout": 0.2, "resume_timeout": 2.0})
    transport.poses_until = clock.t + 0.05
    obs = robot.step(np.array([1.0, 0.0]), 0.5)
    assert transport.received[-1] == "stop" and robot.hold.holding
    assert obs.sample_t.size < 10  # no samples while the robot holds
    x_held = transport.true.copy()
    obs = robot.step(np.array([1.0, 0.0]), 0.2)
    np.testing.assert_allclose(transport.true, x_held)  # still no pose: still stopped
    transport.poses_until = math.inf
    robot.step(np.array([1.0, 0.0]), 0.2)  # the pose is back during this step
    obs = robot.step(np.array([1.0, 0.0]), 0.2)
    assert transport.received[-1] == "velocity" and transport.v[0] > 0
    assert obs.sample_t.size == 4 and robot.hold.holds == 1


def test_geofence_stops_a_robot_leaving_the_box():
    robot, transport, clock = make(geofence=([0.0, 0.0], [0.8, 1.0]),
                                   safety={"geofence_margin": 0.05})
    robot.reset()
    with pytest.raises(RobotError, match=r"geofence: pose \[0\.85\d*, 0\.500\] left the box "
                                         r"\[0\.0, 0\.0\] - \[0\.8, 1\.0\].*stop commanded$"):
        for _ in range(40):
            robot.step(np.array([1.0, 0.0]), 0.1)
    assert transport.received[-1] == "stop" and not transport.v.any()
    with pytest.raises(ValueError, match="geofence"):
        make(geofence=([0.0, 0.0], [0.0, 1.0]))


def test_watchdog_stops_a_robot_whose_command_call_hangs():
    robot, transport, clock = driving(safety={"step_timeout": 0.3})
    released = threading.Event()
    transport.stop = _stop_and_release(transport.stop, released)

    def hang():
        clock.advance(0.2 + 0.3 + 0.1)  # past the step's end plus its timeout
        transport.hang = None
        assert released.wait(10.0), "the watchdog never stopped the robot"

    transport.hang = hang
    with pytest.raises(RobotError, match="timeout: step of 0.2 s not over 0.3 s.*by the watchdog"):
        robot.step(np.array([1.0, 0.0]), 0.2)
    assert transport.received[-1] == "stop" and not transport.v.any()


def test_watchdog_stops_a_robot_whose_next_step_is_late():
    robot, transport, clock = driving(safety={"step_timeout": 0.3})
    released = threading.Event()
    transport.stop = _stop_and_release(transport.stop, released)
    clock.advance(0.5)  # the loop computes (or hangs) between two steps
    assert released.wait(10.0), "the watchdog never stopped the robot"
    assert transport.received[-1] == "stop" and not transport.v.any()
    assert robot.step_watchdog.pauses == 1
    robot.step(np.array([1.0, 0.0]), 0.1)  # the next step drives again
    assert transport.received[-1] == "velocity" and transport.v[0] > 0


def test_unreachable_robot_is_one_line():
    robot, transport, _ = make()

    def refuse():
        raise ConnectionRefusedError("[Errno 111]\nConnection refused")

    transport.open = refuse
    with pytest.raises(RobotError) as exc:
        robot.reset()
    assert str(exc.value) == ("fake: cannot reach the robot (ConnectionRefusedError: "
                              "[Errno 111] Connection refused)")


def test_interrupt_while_waiting_for_the_first_pose_stops():
    robot, transport, clock = make()
    transport.poses_until = -math.inf
    raise_during_step(clock, KeyboardInterrupt(), after=0.1)
    with pytest.raises(KeyboardInterrupt):
        robot.reset()
    assert transport.received[-1] == "stop"


def test_close_stops_and_ends_the_watchdog():
    robot, transport, _ = driving()
    robot.close()
    assert transport.received[-1] == "stop" and transport.closed == 1
    assert robot.step_watchdog._thread is None


def test_watchdog_pieces():
    with pytest.raises(ValueError, match="check_period"):
        StepWatchdog(None, lambda: None, check_period=0.0)


def _stop_and_release(stop, released):
    def wrapped():
        stop()
        released.set()

    return wrapped
