"""scripts/imitation_probe.py: gaps are never below the optimum, agreements are counts of real
decisions, and bad checkpoints or settings get one error line."""

import json

import pytest

from tamp.policy.learned_method import default_checkpoint


@pytest.fixture(autouse=True)
def _options_from_mdp_ceiling(load_script):
    load_script("mdp_ceiling")  # the script takes its options and their checks from there


def test_gaps_and_agreements_are_written_per_setting(tmp_path, capsys, load_script):
    out = tmp_path / "p.json"
    ck = f"capam={default_checkpoint('capam')}"
    assert load_script("imitation_probe").main(["--checkpoints", ck, "--settings", "10x4", "--scenes", "2",
                                                "--width", "4", "-o", str(out)]) == 0
    row = json.loads(out.read_text())["settings"]["10x4"][ck]
    assert row["proven_scenes"] == 2 and row["gap_pct"] >= -1e-9
    for agreed, decisions in row["agreement"].values():
        assert 0 <= agreed <= decisions
    assert sum(d for _, d in row["agreement"].values()) > 0
    assert "| 10 x 4 | capam=" in capsys.readouterr().out


def test_a_checkpoint_of_another_kind_or_no_checkpoint_at_all_gets_an_error_line(tmp_path, capsys, load_script):
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a checkpoint")
    for spec in (f"hrl={default_checkpoint('capam')}", f"hrl={junk}"):
        assert load_script("imitation_probe").main(["--checkpoints", spec, "--settings", "10x4", "--scenes", "1"]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: --checkpoints: ") and err.count("\n") == 1, err


@pytest.mark.parametrize("argv", [["--checkpoints", "foo=x.pt"], ["--checkpoints", "hrl=/no/such.pt"],
                                  ["--checkpoints", "hrl"], ["--checkpoints", f"hrl={default_checkpoint('hrl')}", "--settings", "3x5"],
                                  ["--checkpoints", f"hrl={default_checkpoint('hrl')}", "--width", "0"]])
def test_bad_arguments_get_an_error_line(argv, capsys, load_script):
    assert load_script("imitation_probe").main(argv) == 2
    assert capsys.readouterr().err.startswith("error: ")
