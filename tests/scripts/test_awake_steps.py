"""scripts/awake_steps.py bins sampled World.step calls by the objects awake and puts World.step back."""

from scenes.layout_sim import scene_from_categories


def test_awake_steps_bins_the_sampled_steps_and_restores_world_step(load_script):
    load_script("profile_run")  # the script takes its argument and run helpers from there
    script = load_script("awake_steps")
    from scenes.world import World

    before = World.step
    with World(scene_from_categories(["plate", "cup", "bowl"], 3, "test")) as world:
        world.step(1500)  # settled and asleep
        assert not world.awake_objects()
        with script.awake_steps(every=2) as rows:
            world.wake(["cup_0"])
            for _ in range(10):
                world.step(1)
            world.step(3)  # the 11th call: not sampled
            world.step(4)
        assert World.step is before
    assert sum(n for n, _ in rows.values()) == 5 + 4  # calls 2, 4, ..., 10 (one step each) and 12 (four)
    assert rows.get(1, [0])[0] >= 1 and all(seconds > 0 for _, seconds in rows.values())
