"""REINFORCE improves a tiny policy measurably; runs are seeded and --resume continues exactly."""

from __future__ import annotations

import csv
import dataclasses

import pytest
import torch

from tamp.errors import TampInputError
from tamp.policy.batch import make_batch
from tamp.policy.config import PolicyConfig
from tamp.policy.training import TrainConfig, Trainer, leave_one_out_advantage

TINY = PolicyConfig(kind="capam", dim=16, heads=2, ff_hidden=32, capsule_layers=1, relaxation_hint=False)


def tiny_config(**overrides) -> TrainConfig:
    base = dict(
        policy=TINY, stage1_steps=2, stage2_steps=40, batch_scenes=8, samples=4, lr=3e-3,
        n_min=6, n_max=10, h_min=3, h_max=4, pool_size=64, eval_settings=((8, 3),), eval_scenes=4,
        eval_every=1000, checkpoint_every=1000, seed=0,
    )
    return TrainConfig(**{**base, **overrides})


def sampled_time(trainer: Trainer) -> float:
    batch = make_batch(trainer.pool[:32]).repeat(8)
    with torch.no_grad():
        return trainer.policy.rollout(batch, "sample", gen=torch.Generator().manual_seed(123)).plan_time.mean().item()


def test_leave_one_out_baseline_is_the_mean_of_the_other_samples():
    times = torch.tensor([10.0, 20.0, 30.0, 5.0, 5.0, 5.0], dtype=torch.float64)
    adv = leave_one_out_advantage(times, 3, torch.tensor([2, 2, 2, 1, 1, 1]))
    assert torch.allclose(adv, torch.tensor([7.5, 0.0, -7.5, 0.0, 0.0, 0.0]))


def test_tiny_seeded_run_improves_the_mean_reward(tmp_path):
    trainer = Trainer(tiny_config(), tmp_path, progress=False)
    with torch.no_grad():  # start from the network alone, without the heuristic prior
        trainer.policy.stacking.chain_gain.zero_()
        trainer.policy.stacking.hop_gain.zero_()
    before = sampled_time(trainer)
    for _ in range(40):
        trainer.train_step()
        trainer.step += 1
    after = sampled_time(trainer)
    assert after < 0.97 * before, (before, after)


def test_resume_continues_exactly_like_an_uninterrupted_run(tmp_path):
    cfg = tiny_config(policy=dataclasses.replace(TINY, kind="hrl", close_action=True), stage1_steps=2, stage2_steps=2, eval_every=2)
    straight = Trainer(cfg, tmp_path / "a", progress=False)
    straight.run()
    first = Trainer(dataclasses.replace(cfg, stage2_steps=0), tmp_path / "b", progress=False)
    first.run()
    resumed = Trainer(cfg, tmp_path / "b", resume=True, progress=False)
    assert resumed.step == 2
    resumed.run()
    for name, tensor in straight.policy.state_dict().items():
        assert torch.equal(tensor, resumed.policy.state_dict()[name]), name
    with (tmp_path / "b" / "train_log.csv").open() as handle:
        steps = [int(row["step"]) for row in csv.DictReader(handle)]
    assert steps[0] == 0 and steps[-1] == 4


def test_resume_with_another_config_is_refused(tmp_path):
    Trainer(tiny_config(stage2_steps=1), tmp_path, progress=False).run()
    with pytest.raises(TampInputError, match=r"other options: seed 0 \(now 5\)"):
        Trainer(tiny_config(seed=5), tmp_path, resume=True, progress=False)
    for change in ({"pool_size": 32}, {"lr": 1e-2}, {"eval_scenes": 2}, {"n_max": 12}):  # data and updates
        with pytest.raises(TampInputError, match=f"other options: {next(iter(change))} "):
            Trainer(tiny_config(**change), tmp_path, resume=True, progress=False)
    more = Trainer(tiny_config(stage2_steps=3, max_wall_s=60.0, eval_every=7, threads=2), tmp_path, resume=True, progress=False)
    assert more.step == 1  # longer, with another time limit, evaluation period and thread count


def test_training_scenes_follow_the_configured_generator_mix(tmp_path):
    from tamp.dag import longest_chain
    from tamp.generator import dataset

    uniform = Trainer(tiny_config(chain_fraction=0.0, pool_size=4, batch_scenes=4), tmp_path / "u", progress=False)
    chained = Trainer(tiny_config(chain_fraction=1.0, pool_size=4, batch_scenes=4), tmp_path / "c", progress=False)
    assert [p.scene for p in uniform.eval_problems] == list(dataset("val", 8, 3, 4, chain_fraction=0.0))
    assert [p.scene for p in chained.eval_problems] == list(dataset("val", 8, 3, 4, chain_fraction=1.0))
    for p in chained.pool:  # everything from the H chain: as many categories as the scene's height
        assert len({o.category for o in p.scene.objects}) == longest_chain(p.support.astype(int))


def test_a_pool_smaller_than_a_batch_is_refused_before_any_work():
    with pytest.raises(TampInputError, match="--pool-size 4 is below --batch-scenes 8"):
        tiny_config(pool_size=4)


def test_configs_from_before_the_generator_mix_read_as_the_uniform_mix():
    d = tiny_config().to_dict()
    assert TrainConfig.from_dict(d) == tiny_config()
    del d["chain_fraction"]
    assert TrainConfig.from_dict(d).chain_fraction == 0.0
