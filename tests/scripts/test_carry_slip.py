"""scripts/carry_slip.py in physics: riders of a 6-high carried stack stay put at the derived carry
limit and slide beyond the stack-intact threshold far above it."""

from tamp.execution.checks import SLIP_TOL
from tamp.motion.carry_limits import stack_acceleration_limit


def test_six_high_stack_holds_at_the_derived_limit_and_slips_far_above_it(load_script):
    script = load_script("carry_slip")
    chain = script.STACKS["6-high chain"]
    limit = stack_acceleration_limit([0.5] * len(chain))  # catalogue friction 0.5 throughout
    at_limit = script.run_trial("6-high chain", chain, 0.5, limit)
    assert at_limit.max_slip_m < 0.2 * SLIP_TOL
    assert at_limit.peak_acceleration < 1.2 * limit  # the held object follows the commanded profile
    harsh = script.run_trial("6-high chain", chain, 0.5, 4 * limit)
    assert harsh.max_slip_m > SLIP_TOL


def test_low_friction_lowers_the_limit_in_step_with_physics(load_script):
    """At friction 0.3 the derived limit (0.66 m/s^2) holds, the 0.5-friction one (1.75) does not."""
    script = load_script("carry_slip")
    chain = script.STACKS["nested: small bowl in a bowl on a plate"]
    low = stack_acceleration_limit([0.3] * len(chain))
    assert script.run_trial("nested", chain, 0.3, low).max_slip_m < 0.2 * SLIP_TOL
    assert script.run_trial("nested", chain, 0.3, stack_acceleration_limit([0.5] * len(chain))).max_slip_m > SLIP_TOL


def test_the_world_physics_rate_slips_as_1_khz_does(load_script):
    """The world's 500 Hz step tracking every second 1 ms sample gives the slips of one step per
    sample at 1 kHz: the same riders hold (within 0.5 mm of each other) and the same slide."""
    from scenes.world import DT

    script = load_script("carry_slip")
    assert DT > 0.001  # what this compares: the world's own, coarser step against 1 kHz
    for name, friction, accel in (("tall: lid on a cup on a saucer", 0.5, 2.0),
                                  ("nested: small bowl in a bowl on a plate", 0.3, 1.0)):
        chain = script.STACKS[name]
        fine = script.run_trial(name, chain, friction, accel, time_step=0.001)
        ours = script.run_trial(name, chain, friction, accel)
        assert (fine.max_slip_m > SLIP_TOL) == (ours.max_slip_m > SLIP_TOL), name
        if fine.max_slip_m <= SLIP_TOL:
            assert abs(fine.max_slip_m - ours.max_slip_m) < 0.0005, name
        assert abs(fine.peak_acceleration - ours.peak_acceleration) < 0.1 * fine.peak_acceleration, name


def test_solver_settings_reach_the_carry_world(load_script):
    """--solver-iterations reaches the trial's physics engine and --solver-residual its world
    (PyBullet does not report the residual back); both default to the world's."""
    import pybullet as pb

    from scenes.world import SOLVER_ITERATIONS, SOLVER_RESIDUAL

    script = load_script("carry_slip")
    chain = script.STACKS["flat: plate on a tray"]
    for iterations, residual in ((None, None), (37, 1e-3)):
        world, _, _ = script._carry_world(chain, 0.5, solver_iterations=iterations, solver_residual=residual)
        try:
            params = pb.getPhysicsEngineParameters(physicsClientId=world.client)
            assert params["numSolverIterations"] == (iterations or SOLVER_ITERATIONS)
            assert world.solver_residual == (residual or SOLVER_RESIDUAL)
        finally:
            world.close()


def test_a_cruise_glides_most_of_a_turning_carry_and_slips_as_stepping_it_does(load_script):
    """The executor's cruise (scenes.world_physics.follow: constant-velocity stretches glide while
    the stack rests on the held object) gives the 6-high chain's slip and the held object's peak
    acceleration of stepping every step in physics, on a drive that turns half a circle as the
    carries to the cabinet do, in well under the physics steps."""
    import math

    import numpy as np

    script = load_script("carry_slip")
    chain = script.STACKS["6-high chain"]
    glided = script.run_trial("6-high chain", chain, 0.5, 1.75, turn=np.pi)
    stepped = script.run_trial("6-high chain", chain, 0.5, 1.75, turn=np.pi, cruise=False)
    assert glided.duration_s == stepped.duration_s
    assert glided.physics_steps < 0.6 * stepped.physics_steps
    assert stepped.physics_steps == math.ceil(round(stepped.duration_s / 0.001) / 2)  # every step without cruise
    assert abs(glided.max_slip_m - stepped.max_slip_m) < 0.0003
    assert abs(glided.peak_acceleration - stepped.peak_acceleration) < 0.05 * stepped.peak_acceleration
