"""The exported program's clock (tamp.motion.program_clock): one motion after another, a concurrent
one from its partner's start plus its offset, the gripper holding everything; in seconds or in
integer nanoseconds alike."""

from tamp.motion.program_clock import ProgramClock


def test_a_tuck_a_drive_beside_it_and_a_transit_during_the_drive():
    p = ProgramClock()
    p.run(0, "arm", p.start(), 0.3)                  # tuck: 0 - 0.3
    p.run(1, "base", p.start(0, 0.0), 2.0)           # drive beside it: 0 - 2.0
    p.run(2, "arm", p.start(1, 1.4), 0.8)            # transit 1.4 s into the drive: 1.4 - 2.2
    assert p.start_at == {0: 0.0, 1: 0.0, 2: 1.4}
    assert p.free_at == {"arm": 2.2, "base": 2.0}
    assert abs(p.now - 2.2) < 1e-12                  # the program: 2.2 s for 3.1 s of motion
    p.wait(3, 0.5)                                   # a grasp holds both groups from the end
    assert p.start_at[3] == p.now - 0.5 and abs(p.start() - 2.7) < 1e-12


def test_integer_nanoseconds_stay_integers():
    p = ProgramClock()
    p.run(0, "base", p.start(), 2_000_000_000)
    p.run(1, "arm", p.start(0, 1_250_000_000), 1_000_000_000)
    p.wait(2, 40_000_000)
    assert (p.now, p.start_at[1]) == (2_290_000_000, 1_250_000_000)
    assert all(isinstance(v, int) for v in (p.now, *p.start_at.values(), *p.free_at.values()))


def test_a_motion_not_concurrent_waits_for_everything_before_it():
    p = ProgramClock()
    p.run(0, "base", p.start(), 1.0)
    p.run(1, "arm", p.start(0, 0.2), 3.0)            # ends after the drive
    assert p.start() == 3.2                          # the next plain motion waits for the arm too
