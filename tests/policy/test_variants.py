"""The paper's policies vs the hint-fed ablation: inputs, priors, close action, checkpoints, sampling."""

from __future__ import annotations

import json

import pytest

from tamp.cli import main
from tamp.grouping import solve_problem
from tamp.policy.batch import make_batch
from tamp.policy.checkpoint import load_policy
from tamp.policy.config import PolicyConfig
from tamp.policy.learned_method import default_checkpoint

from .conftest import problem_of, tiny_policy

KINDS = ("hrl", "amrl", "capam")


@pytest.mark.parametrize("kind", KINDS)
def test_shipped_paper_checkpoints_are_paper_faithful_and_the_hint_ones_are_not(kind):
    paper = load_policy(default_checkpoint(kind), kind)
    hint = load_policy(default_checkpoint(kind, "_hint"), kind)
    assert paper.cfg.paper_faithful and not hint.cfg.paper_faithful
    names = {name for name, _ in paper.named_parameters()}
    assert not names & {"stacking.chain_gain", "stacking.hop_gain", "stacking.hint_gain", "stacking.start_gain", "stacking.close_gain"}
    assert paper.stacking.close_head is None
    assert {"stacking.hint_gain", "stacking.close_gain"} <= {name for name, _ in hint.named_parameters()}


def test_close_prior_exists_only_with_the_hint():
    assert tiny_policy("hrl", close_action=True).stacking.close_gain is not None
    no_hint = tiny_policy("hrl", close_action=True, relaxation_hint=False)
    assert no_hint.stacking.close_gain is None
    # untrained, without the hint: the close action no longer fires on every step (it did: blocked was always true)
    p = problem_of(40, 6, 2)
    plan = no_hint.rollout(make_batch([p]), "greedy")
    assert plan.n_groups.item() < 0.5 * p.m


def test_without_priors_the_gains_are_fixed_zeros_and_not_saved():
    policy = tiny_policy("capam", priors=False)
    state = policy.state_dict()
    assert not any(key.endswith("_gain") for key in state)
    assert float(policy.stacking.hop_gain) == 0.0 and not policy.stacking.hop_gain.requires_grad


def test_paper_faithful_needs_every_paper_choice():
    paper = PolicyConfig(relaxation_hint=False, priors=False, close_action=False, semantic_rule=True, layer_rule=True)
    assert paper.paper_faithful
    for change in ({"relaxation_hint": True}, {"priors": True}, {"close_action": True}, {"layer_rule": False}):
        assert not PolicyConfig(**{**paper.__dict__, **change}).paper_faithful


@pytest.mark.parametrize("method", ["hrl", "hrl_hint", "capam_hint", "amrl_hint"])
def test_variants_plan_through_the_registry_with_their_own_checkpoint(method):
    plan = solve_problem(problem_of(20, 5, 1), method)
    assert plan.info["checkpoint"] == f"{method}_default.pt" and plan.info["policy"] == method


def test_higher_temperature_samples_really_vary():
    p = problem_of(30, 6, 4)
    distinct = {}
    for temperature in (0.05, 4.0):
        plans = [solve_problem(p, "capam_hint", seed=s, options={"mode": "sample", "temperature": temperature}).groups for s in range(8)]
        distinct[temperature] = len({frozenset(map(tuple, g)) for g in plans})
    assert distinct[0.05] <= 2 < 6 <= distinct[4.0]


def test_bad_temperature_is_an_input_error(tmp_path, capsys):
    from tamp.scene import save_scene

    scene_file = tmp_path / "scene.json"
    save_scene(problem_of(9, 4, 0).scene, scene_file)
    assert main(["group", str(scene_file), "--method", "hrl_hint", "--option", "temperature=0"]) == 2
    assert "temperature" in capsys.readouterr().err


def test_train_paper_flag_writes_a_paper_faithful_config(tmp_path):
    out = tmp_path / "run"
    assert main(["train", "--kind", "capam", "--paper", "--out", str(out), "--stage2-steps", "1", "--batch-scenes", "2",
                 "--samples", "2", "--pool-size", "4", "--eval-scenes", "1", "--n-range", "9,12", "--eval-settings", "10x4, 12X5",
                 "--quiet"]) == 0
    written = json.loads((out / "train_config.json").read_text())
    assert PolicyConfig.from_dict(written["policy"]).paper_faithful
    assert written["eval_settings"] == [[10, 4], [12, 5]]  # evaluated near the training sizes, as asked


def test_relax_hrl_keeps_the_faster_of_relax_and_hrl_hint_with_relax_bound():
    from tamp.generator import dataset
    from tamp.grouping import GroupingProblem
    from tamp.relations import get_relations

    winners = set()
    for height, index in ((8, 38), (7, 39)):  # test scenes where hrl_hint beat relax in Tables I-III
        scene = next(dataset("test", 30, height, 1, start=index))
        p = GroupingProblem(scene, get_relations(scene))
        plan = solve_problem(p, "relax_hrl")
        relax, hint = solve_problem(p, "relax"), solve_problem(p, "hrl_hint")
        assert plan.plan_time_s == pytest.approx(min(relax.plan_time_s, hint.plan_time_s))
        assert plan.info["bound_s"] == pytest.approx(relax.info["bound_s"])
        assert plan.info["gap"] <= relax.info["gap"] + 1e-12
        winners.add(plan.info["winner"])
    assert "hrl_hint" in winners
