"""scripts/mdp_ceiling.py: no plan it reports beats the optimum, its gaps are written per
setting, and bad settings are refused."""

import json

import pytest

from tamp.policy.scene_pool import parse_settings


def test_the_ceiling_lies_between_the_optimum_and_the_policy(tmp_path, capsys, load_script):
    out = tmp_path / "c.json"
    assert load_script("mdp_ceiling").main(["--settings", "12x4", "--scenes", "2", "--width", "8", "-o", str(out)]) == 0
    data = json.loads(out.read_text())["settings"]["12x4"]
    times, rows = data["times"], data["summary"]
    for k, opt in enumerate(times["exact"]):
        for name, t in times.items():
            assert t[k] >= opt - 1e-6, name  # nothing beats the optimum
    hrl_mdp = next(r for r in rows if r.startswith("hrl MDP"))
    assert rows[hrl_mdp]["scenes"] == 2 and rows[hrl_mdp]["gap"] >= -1e-9
    assert "| 12x4 | hrl |" in capsys.readouterr().out


@pytest.mark.parametrize("argv", [["--settings", "12by4"], ["--settings", "3x5"], ["--width", "0"], ["--scenes", "0"]])
def test_bad_arguments_get_an_error_line(argv, capsys, load_script):
    assert load_script("mdp_ceiling").main(argv) == 2
    assert capsys.readouterr().err.startswith("error: ")


def test_settings_parse_as_n_by_h():
    assert parse_settings(["30x6", "50X8"]) == [(30, 6), (50, 8)]
    for bad in ("30", "30x0", "4x6", "x6", "30x9"):
        with pytest.raises(ValueError):
            parse_settings([bad])
