# Copyright 2026 monowheel_sim developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.
"""The world's ROS-free parts on a fake clock: pacer, inbox, stepper commands, lockstep."""

from __future__ import annotations

import threading

import pytest

from monowheel_sim.model import MonowheelModel, MonowheelParams
from monowheel_sim.world.inbox import Inbox, InboxClosedError
from monowheel_sim.world.lockstep import Lockstep, Verdict
from monowheel_sim.world.pacing import WAKE_MARGIN_NS, Pacer, Turn
from monowheel_sim.world.stepper import CommandError, Stepper

MS = 1_000_000  # ns


class FakeClock:
    """A monotonic clock [ns] that moves only when told."""

    def __init__(self) -> None:
        self.ns = 5_000 * MS

    def __call__(self) -> int:
        return self.ns

    def advance(self, ns: int) -> None:
        self.ns += ns


def pacer(clock: FakeClock, rtf: float = 1.0) -> Pacer:
    """1 kHz physics, a publish boundary every 10 steps, 0.1 s most catch-up."""
    return Pacer(clock, physics_rate_hz=1000.0, boundary_steps=10, real_time_factor=rtf,
                 max_catch_up_s=0.1)


def test_real_time_steps_are_those_the_wall_clock_has_reached() -> None:
    clock = FakeClock()
    p = pacer(clock)
    assert p.steps_due(0) == Turn(0)
    # The first boundary (step 10) is due 10 ms after the start, plus the margin.
    assert p.sleep_s(0) == pytest.approx((10 * MS + WAKE_MARGIN_NS) * 1e-9)
    clock.advance(10 * MS + WAKE_MARGIN_NS)
    assert p.steps_due(0) == Turn(10)
    assert p.sleep_s(10) == pytest.approx(10e-3, abs=1e-12)
    # A wall time belongs to the step it has reached (floor), never one before the sim's.
    assert p.step_at(clock() + 4_999_999, 10) == 15
    assert p.step_at(clock() - 8 * MS, 10) == 10
    assert p.catch_ups == p.overruns == 0


def test_half_real_time_takes_twice_the_wall_time() -> None:
    clock = FakeClock()
    p = pacer(clock, rtf=0.5)
    assert p.tick_period_s == pytest.approx(0.02)
    clock.advance(20 * MS)
    assert p.steps_due(0) == Turn(10)
    assert p.sleep_s(10) == pytest.approx((20 * MS + WAKE_MARGIN_NS) * 1e-9)


def test_a_late_wake_up_catches_up_and_is_counted() -> None:
    clock = FakeClock()
    p = pacer(clock)
    clock.advance(35 * MS)  # three and a half boundaries late
    assert p.steps_due(0) == Turn(35)
    assert p.catch_ups == 1 and p.overruns == 0
    # The next boundary is step 40, due at 40 ms from the anchor: 5 ms from now.
    assert p.sleep_s(35) == pytest.approx((5 * MS + WAKE_MARGIN_NS) * 1e-9)
    # Two boundaries' worth is not a catch-up.
    clock.advance(20 * MS)
    assert p.steps_due(35) == Turn(20)
    assert p.catch_ups == 1


def test_an_overrun_drops_what_is_beyond_the_catch_up_limit_and_moves_the_anchor() -> None:
    clock = FakeClock()
    p = pacer(clock)
    clock.advance(250 * MS)  # 250 steps due, at most 100 at once
    assert p.steps_due(0) == Turn(100, dropped=150)
    assert p.overruns == 1 and p.stats.overruns == 1 and p.catch_ups == 1
    # The dropped time is not owed: from step 100, now, the schedule runs in real time again.
    assert p.steps_due(100) == Turn(0)
    clock.advance(10 * MS)
    assert p.steps_due(100) == Turn(10)
    assert p.take_stats().overruns == 1
    assert p.stats.overruns == 0 and p.overruns == 1  # the window restarts, the total stays


def test_as_fast_as_possible_runs_to_the_next_boundary_and_never_sleeps() -> None:
    clock = FakeClock()
    p = pacer(clock, rtf=0.0)
    assert p.steps_due(0) == Turn(10)
    assert p.steps_due(13) == Turn(7)
    assert p.sleep_s(20) == 0.0
    clock.advance(10_000 * MS)
    assert p.step_at(clock(), 42) == 42  # a wall time belongs to the step the sim is at
    assert p.overruns == p.catch_ups == 0


def test_pause_owes_nothing_and_resume_starts_from_now() -> None:
    clock = FakeClock()
    p = pacer(clock)
    clock.advance(10 * MS)
    assert p.steps_due(0) == Turn(10)
    p.pause()
    clock.advance(5_000 * MS)
    assert p.steps_due(10) == Turn(0)
    assert p.sleep_s(10) is None
    assert p.step_at(clock(), 10) == 10
    p.restart(10)  # a reset or a rate change while paused keeps it paused
    assert p.paused and p.steps_due(10) == Turn(0)
    p.resume(10)
    assert p.steps_due(10) == Turn(0)
    clock.advance(10 * MS)
    assert p.steps_due(10) == Turn(10)
    assert p.overruns == 0


def test_tick_statistics_measure_the_wake_up_periods() -> None:
    clock = FakeClock()
    p = pacer(clock)
    for period_ms in (10, 12, 8):  # the first tick only starts the measurement
        p.tick()
        clock.advance(period_ms * MS)
    p.tick()
    stats = p.take_stats()
    assert stats.ticks == 3
    assert stats.mean == pytest.approx(0.010)
    assert stats.std == pytest.approx((8e-6 / 3) ** 0.5)
    assert stats.period_max_dev == pytest.approx(0.002)
    assert p.take_stats().ticks == 0


def test_a_new_rate_takes_effect_at_the_restart() -> None:
    clock = FakeClock()
    p = pacer(clock)
    p.configure(physics_rate_hz=1000.0, boundary_steps=20, real_time_factor=2.0)
    p.restart(7)
    clock.advance(10 * MS)
    assert p.steps_due(7) == Turn(20)
    assert p.max_steps == 100
    with pytest.raises(ValueError, match='out of range'):
        p.configure(physics_rate_hz=0.0, boundary_steps=1, real_time_factor=1.0)


# ---------------------------------------------------------------------- inbox

def test_the_inbox_keeps_arrival_order_and_times() -> None:
    clock = FakeClock()
    woken: list[int] = []
    inbox = Inbox(lambda: woken.append(clock()), clock)
    done: list[str] = []
    inbox.post(lambda: done.append('torque'))
    clock.advance(3 * MS)
    inbox.post(lambda: done.append('brake'))
    items = inbox.take()
    assert [a.wall_ns for a in items] == [5_000 * MS, 5_003 * MS] == woken
    for a in items:
        a.run()
    assert done == ['torque', 'brake']
    assert inbox.take() == []


def test_a_call_waits_for_the_writer_and_gets_its_answer_or_its_error() -> None:
    inbox = Inbox(lambda: None)
    stop = threading.Event()

    def writer() -> None:
        while not stop.is_set():
            for a in inbox.take():
                a.run()
            stop.wait(0.001)

    thread = threading.Thread(target=writer)
    thread.start()
    try:
        assert inbox.call(lambda: 42) == 42

        def refuse() -> None:
            msg = 'reset refused'
            raise ValueError(msg)

        with pytest.raises(ValueError, match='reset refused'):
            inbox.call(refuse)
    finally:
        stop.set()
        thread.join()
    with pytest.raises(TimeoutError, match=r'did not answer within 0\.01 s'):
        inbox.call(lambda: 1, timeout_s=0.01)  # nobody takes it


def test_a_closed_inbox_refuses_and_frees_who_waits() -> None:
    inbox = Inbox(lambda: None)
    got: list[BaseException] = []

    def caller() -> None:
        try:
            inbox.call(lambda: 1, timeout_s=10.0)
        except InboxClosedError as exc:
            got.append(exc)

    thread = threading.Thread(target=caller)
    thread.start()
    while not inbox._items:  # the call has queued its arrival
        threading.Event().wait(0.001)
    inbox.close('shutting down')
    thread.join(5.0)
    assert len(got) == 1 and 'shutting down' in str(got[0])
    with pytest.raises(InboxClosedError):
        inbox.post(lambda: None)


# ---------------------------------------------------------------------- stepper

def test_commands_in_one_call_latch_at_one_step_all_or_none() -> None:
    sim = Stepper(MonowheelModel(MonowheelParams()), 1e-3, (0.0, 0.0, 0.0, 0.0))
    sim.run(5)
    sim.commands({'torque': 2.0, 'brake': 1.0})
    assert (sim.torque.value, sim.brake.value) == (2.0, 1.0)
    assert sim.torque.received_step == sim.brake.received_step == 5
    sim.run(3)
    with pytest.raises(CommandError, match='cmd_brake: must be >= 0 N m'):
        sim.commands({'torque': 4.0, 'brake': -1.0})
    assert (sim.torque.value, sim.torque.received_step) == (2.0, 5)  # nothing changed
    assert sim.rejected == 1
    sim.commands({'brake': 0.5})
    assert (sim.torque.received_step, sim.brake.received_step) == (5, 8)


# ---------------------------------------------------------------------- lockstep

TOPICS = ('/cmd_torque', '/cmd_brake', '/cmd_couples')


def test_lockstep_goes_once_every_registered_controller_answered() -> None:
    clock = FakeClock()
    lock = Lockstep(TOPICS, 1_000 * MS, clock)
    assert lock.mode == 'start'
    pubs = {'/cmd_torque': 1, '/cmd_brake': 1, '/cmd_couples': 0}  # controller_node
    assert lock.registered(pubs) and not lock.registered(dict.fromkeys(TOPICS, 0))
    lock.wait(pubs)
    assert lock.mode == 'locked'
    lock.answer('/cmd_torque')
    assert lock.check(pubs) == Verdict(go=False, wait_ns=1_000 * MS)
    assert lock.missing(pubs) == '/cmd_torque 1 of 1, /cmd_brake 0 of 1'
    lock.answer('/cmd_brake')
    assert lock.check(pubs).go and lock.periods == 1
    # A second controller on cmd_couples, registered when the next wait began, must answer.
    two = {**pubs, '/cmd_couples': 1}
    lock.wait(two)
    lock.answer('/cmd_torque')
    lock.answer('/cmd_brake')
    assert not lock.check(two).go
    lock.answer('/cmd_couples')
    assert lock.check(two).go
    # One that registers during a wait is not waited for until the next one.
    lock.wait(pubs)
    lock.answer('/cmd_torque')
    lock.answer('/cmd_brake')
    assert lock.check(two).go


def test_lockstep_times_out_runs_free_and_locks_again() -> None:
    clock = FakeClock()
    lock = Lockstep(TOPICS, 300 * MS, clock)
    pubs = {'/cmd_torque': 1, '/cmd_brake': 0, '/cmd_couples': 0}
    lock.wait(pubs)
    clock.advance(200 * MS)
    assert lock.check(pubs) == Verdict(go=False, wait_ns=100 * MS)
    clock.advance(100 * MS)
    assert lock.check(pubs) == Verdict(go=False, timed_out=True)
    assert lock.mode == 'free' and lock.timeouts == 1
    # Free: a period without every answer keeps it free, one with them locks it again.
    assert not lock.free_boundary(pubs)
    lock.answer('/cmd_torque')
    assert lock.free_boundary(pubs)
    assert lock.mode == 'locked'
    # A controller that has gone (its publisher no longer counted) is not waited for; with
    # none left the barrier is never complete (the timeout decides).
    gone = dict.fromkeys(TOPICS, 0)
    assert not lock.check(gone).go
    with pytest.raises(ValueError, match='must be > 0'):
        Lockstep(TOPICS, 0, clock)


def test_a_wait_without_controllers_never_times_out_until_one_comes() -> None:
    clock = FakeClock()
    lock = Lockstep(TOPICS, 300 * MS, clock)
    none = dict.fromkeys(TOPICS, 0)
    lock.wait(none)  # a boundary reached by ~/step, no controller there
    clock.advance(10_000 * MS)
    assert lock.check(none) == Verdict(go=False, wait_ns=300 * MS)
    assert lock.mode == 'locked' and lock.timeouts == 0
    # A controller comes: it is waited for from now, and the timeout counts from now.
    one = {**none, '/cmd_couples': 1}
    clock.advance(5 * MS)
    assert lock.check(one) == Verdict(go=False, wait_ns=300 * MS)
    clock.advance(299 * MS)
    assert not lock.check(one).timed_out
    lock.answer('/cmd_couples')
    assert lock.check(one).go
