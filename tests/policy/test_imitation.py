"""The imitation warm start: demonstrations are episodes of the policy's own MDP, the loss is the
teacher-forced cross-entropy, and a few steps of it make the greedy decode follow the search."""

from __future__ import annotations

import csv
import dataclasses
import math

import pytest
import torch

from tamp.errors import TampInputError
from tamp.policy.batch import make_batch
from tamp.policy.imitation import (
    agreement,
    demonstrate,
    demonstrations,
    imitation_loss,
    start_layers_of,
)
from tamp.policy.reachable import best_reachable
from tamp.policy.stacking_env import StackingEnv
from tamp.policy.training import TrainConfig, Trainer, stage_of

from .conftest import problem_of, tiny_policy

PAPER = dict(relaxation_hint=False, priors=False, close_action=False, semantic_rule=True, layer_rule=True)


def replay(demo, semantic_rule=True, layer_rule=True) -> StackingEnv:
    batch = make_batch([demo.problem])
    env = StackingEnv(batch, torch.tensor([demo.start_layer]), semantic_rule=semantic_rule, layer_rule=layer_rule)
    for a in demo.actions:
        env.step(torch.tensor([a]))  # raises if the action is outside the mask
    return env


@pytest.mark.parametrize("kind", ["hrl", "capam", "amrl"])
def test_a_demonstration_is_an_episode_of_the_policys_own_mdp(kind):
    policy = tiny_policy(kind, **PAPER)
    problem = problem_of(14, 4, 3)
    layers = start_layers_of(policy, [problem])[0]
    if kind != "hrl":
        assert layers == tuple(problem.dag.layer_of[: problem.m])  # Algorithm 1's layers
    demo = demonstrate(problem, layers, 8, semantic_rule=True, layer_rule=True)
    assert len(demo.actions) == problem.m and sorted(demo.actions) == list(range(problem.m))
    env = replay(demo)
    assert env.all_done
    assert float(env.plan_time()[0]) == pytest.approx(demo.plan_time_s, abs=1e-9)


def test_the_demonstration_is_the_beam_searchs_best_plan():
    problem = problem_of(12, 4, 5)
    demo = demonstrate(problem, (1,) * problem.m, 16, semantic_rule=True, layer_rule=True)
    best = best_reachable(problem, 16, start_layers="all")
    assert demo.plan_time_s == pytest.approx(best.plan_time_s, abs=1e-9)
    assert replay(demo).groups()[0] == best.groups


def test_the_loss_is_the_mean_negative_log_probability_of_the_demonstrated_decisions():
    policy = tiny_policy("capam", **PAPER)
    problems = [problem_of(9, 3, 1), problem_of(12, 4, 2)]
    demos = demonstrations(policy, problems, 4)
    with torch.no_grad():
        loss = float(imitation_loss(policy, demos))
        total, decisions = 0.0, 0
        for d in demos:  # one scene at a time, unpadded
            batch = make_batch([d.problem])
            env = StackingEnv(batch, torch.tensor([d.start_layer]), semantic_rule=True, layer_rule=True)
            cache = policy.stacking.encode(batch, env.start_layer)
            for a in d.actions:
                total -= float(torch.log_softmax(policy.stacking.logits(cache, env), dim=-1)[0, a])
                decisions += 1
                env.step(torch.tensor([a]))
    assert loss == pytest.approx(total / decisions, rel=1e-5)


def test_imitation_makes_the_greedy_decode_follow_the_search():
    torch.manual_seed(0)
    policy = tiny_policy("capam", **PAPER).train()
    problems = [problem_of(10, 4, s) for s in range(6)]
    demos = demonstrations(policy, problems, 16)
    opt = torch.optim.Adam(policy.parameters(), lr=1e-2)
    first = float(imitation_loss(policy, demos).detach())
    before = agreement(policy, demos)
    for _ in range(150):
        opt.zero_grad()
        loss = imitation_loss(policy, demos)
        loss.backward()
        opt.step()
    assert float(loss.detach()) < 0.3 * first, (first, float(loss.detach()))
    policy.eval()
    after = agreement(policy, demos)
    assert [d for _, d in after.values()] == [d for _, d in before.values()]  # the same decisions, counted alike
    assert sum(a for a, _ in after.values()) > sum(a for a, _ in before.values())
    assert after["continue"][0] == after["continue"][1]  # fitted: every continuation as demonstrated
    with torch.no_grad():
        r = policy.rollout(make_batch(problems), "greedy")
    teacher = sum(d.plan_time_s for d in demos)
    assert float(r.plan_time.sum()) == pytest.approx(teacher, rel=0.02)


def test_policies_with_an_early_close_cannot_imitate():
    policy = tiny_policy("capam", relaxation_hint=False, close_action=True)
    demos = demonstrations(policy, [problem_of(8, 3, 1)], 4)
    with pytest.raises(ValueError, match="early close"):
        imitation_loss(policy, demos)


def test_stage_zero_comes_first_and_counts_in_the_steps(tmp_path):
    from .test_training import TINY, tiny_config

    cfg = tiny_config(policy=TINY.__class__(**{**TINY.__dict__, **PAPER}), imitation_steps=3, stage2_steps=2,
                      imitation_batch=8, eval_every=5)
    assert [stage_of(cfg, s) for s in range(5)] == [0, 0, 0, 2, 2]
    trainer = Trainer(cfg, tmp_path, progress=False)
    before = [p.detach().clone() for p in trainer.policy.stacking.parameters()]
    summary = trainer.run()
    assert trainer.step == cfg.total_steps == 5
    assert summary["step"] == 5 and isinstance(summary["step"], int)  # counts stay integers in the summary
    assert any(not torch.equal(a, b) for a, b in zip(before, trainer.policy.stacking.parameters(), strict=True))
    rows = list(csv.DictReader((tmp_path / "train_log.csv").open()))
    assert [r["stage"] for r in rows] == ["0", "0", "0", "0", "2", "2"]  # row 0: the evaluation before training
    assert all(math.isfinite(float(r["loss"])) for r in rows[1:4])
    old = {k: v for k, v in cfg.to_dict().items() if not k.startswith("imitation_")}  # a config from before stage 0
    assert TrainConfig.from_dict(old).imitation_steps == 0


def test_a_resume_with_other_stage_options_is_refused(tmp_path):
    from .test_training import TINY, tiny_config

    cfg = tiny_config(policy=TINY.__class__(**{**TINY.__dict__, **PAPER}), imitation_steps=2, stage2_steps=0,
                      imitation_batch=8, eval_every=5)
    Trainer(cfg, tmp_path, progress=False).run()
    for change in ({"imitation_steps": 0}, {"imitation_width": 4}, {"imitation_batch": 4}):
        with pytest.raises(TampInputError, match=f"other options: {next(iter(change))} "):
            Trainer(dataclasses.replace(cfg, stage2_steps=2, **change), tmp_path, resume=True, progress=False)
    resumed = Trainer(dataclasses.replace(cfg, stage2_steps=2), tmp_path, resume=True, progress=False)
    assert resumed.step == 2 and stage_of(resumed.cfg, resumed.step) == 2


def test_stage_zero_settings_that_cannot_work_are_refused_before_any_search():
    from .test_training import TINY, tiny_config

    paper = TINY.__class__(**{**TINY.__dict__, **PAPER})
    with pytest.raises(TampInputError, match="no early close"):
        tiny_config(policy=TINY.__class__(**{**TINY.__dict__, "close_action": True}), imitation_steps=2)
    with pytest.raises(TampInputError, match="--stage1-steps 0"):
        tiny_config(policy=dataclasses.replace(paper, kind="hrl"), imitation_steps=2, stage1_steps=3, init_from="x.pt")
    with pytest.raises(TampInputError, match="--init-from a trained hrl"):
        tiny_config(policy=dataclasses.replace(paper, kind="hrl"), imitation_steps=2, stage1_steps=0)
    with pytest.raises(TampInputError, match="at least 1"):
        tiny_config(policy=paper, imitation_steps=2, imitation_batch=0)
    assert tiny_config(policy=dataclasses.replace(paper, kind="hrl"), imitation_steps=2, stage1_steps=0,
                       init_from="x.pt").imitation_steps == 2


def test_a_search_under_start_layers_of_the_wrong_shape_is_refused():
    problem = problem_of(9, 3, 1)
    with pytest.raises(ValueError, match="shape"):
        demonstrate(problem, (1,) * (problem.m + 1), 4, semantic_rule=True, layer_rule=True)
