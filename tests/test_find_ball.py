"""The find-the-ball episode (thesis Appendix B): head kinematics, geometry, an episode end to end."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from nao_fusion import cli
from nao_fusion.speech import audio, recognition, synthesis
from nao_fusion.studies import find_ball as fb


def test_head_look_at_puts_the_point_on_the_optical_axis():
    from nao_fusion.sim.robot import NaoHead

    head = NaoHead()
    try:
        for point in [(1.5, 0.5, 0.05), (0.8, -0.6, 0.05), (3.0, 1.0, 0.05)]:
            yaw, pitch = head.look_at(point)
            uv = head.camera(yaw, pitch).project(np.array([point]))[0]
            k = head.camera_model.intrinsics
            assert np.hypot(uv[0] - k.cx, uv[1] - k.cy) < 0.5
        with pytest.raises(ValueError, match="pitch_deg"):
            head.camera_pose(0.0, 45.0)
    finally:
        head.close()


def test_floor_position_inverts_the_projection():
    from nao_fusion.sim.robot import NaoHead

    head = NaoHead()
    try:
        cam = head.camera(20.0, 15.0)
    finally:
        head.close()
    ball = np.array([[1.4, 0.45, fb.BALL_RADIUS_M]])
    u, v = cam.project(ball)[0]
    x, y, _ = fb.floor_position(cam, u, v, fb.BALL_RADIUS_M)
    assert (x, y) == pytest.approx((1.4, 0.45), abs=1e-6)
    assert fb.floor_position(cam, u, -1000.0, fb.BALL_RADIUS_M) is None  # above the horizon


def test_setup_is_seeded_and_rejects_bad_input():
    a, b = fb.episode_setup(7), fb.episode_setup(7)
    assert a == b and 3 <= len(a.scene.balls) <= 6
    assert len({ball.colour for ball in a.scene.balls}) == len(a.scene.balls)
    with pytest.raises(ValueError, match="colour"):
        fb.episode_setup(7, "magenta")
    with pytest.raises(ValueError, match="seed"):
        fb.episode_setup(-1)


def test_answer_wording():
    assert (
        fb.answer_text("green", (2.0, -1.0))
        == "I found the green ball, 2.2 metres ahead, on the right."
    )
    assert (
        fb.answer_text("green", (2.0, 0.1)) == "I found the green ball, 2.0 metres straight ahead."
    )
    with pytest.raises(ValueError, match="position_xy: expected finite"):
        fb.answer_text("green", (float("nan"), 1.0))
    with pytest.raises(TypeError, match="position_xy"):
        fb.answer_text("green", "left")


def test_quick_episode_end_to_end_is_deterministic(tmp_path):
    outs = []
    for name in ("a", "b"):
        out = tmp_path / name
        assert (
            cli.main(
                [
                    "demo",
                    "find-ball",
                    "--colour",
                    "red",
                    "--seed",
                    "2",
                    "--quick",
                    "--out",
                    str(out),
                ]
            )
            == 0
        )
        outs.append(out)
    record = json.loads((outs[0] / "episode.json").read_text())
    assert record["requested"] == "red" and record["recognised"] is None
    assert record["found"] and record["truth"]["requested_present"]
    assert record["truth"]["position_error_m"] < 0.1
    assert record["answer"].startswith("I found the red ball")
    assert 1 <= record["views"] <= 4 and len(record["view_log"]) == record["views"]
    for name in ("episode.json", "episode.gif"):
        assert (outs[0] / name).read_bytes() == (outs[1] / name).read_bytes()
    if synthesis.espeak_available():
        rate, samples = audio.read_wav(outs[0] / "answer.wav")
        assert rate == 22050 and samples.size > rate


def test_demo_rejects_a_bad_colour_and_a_bad_wav(tmp_path, capsys):
    assert cli.main(["demo", "find-ball", "--colour", "magenta", "--out", str(tmp_path)]) == 1
    assert "colour: expected one of" in capsys.readouterr().err
    (tmp_path / "bad.wav").write_text("no audio here")
    assert (
        cli.main(
            ["demo", "find-ball", "--speech", str(tmp_path / "bad.wav"), "--out", str(tmp_path)]
        )
        == 1
    )
    err = capsys.readouterr().err
    assert "not a readable WAV" in err and "Traceback" not in err


@pytest.mark.skipif(
    not synthesis.espeak_available(), reason="espeak-ng is not installed (Debian package espeak-ng)"
)
def test_demo_with_a_spoken_command(tmp_path):
    rate, samples = synthesis.synthesise("nao please find the red ball", "en-gb", 175)
    wav = audio.write_wav(tmp_path / "command.wav", rate, samples)
    out = tmp_path / "out"
    assert (
        cli.main(
            ["demo", "find-ball", "--speech", str(wav), "--seed", "2", "--quick", "--out", str(out)]
        )
        == 0
    )
    record = json.loads((out / "episode.json").read_text())
    assert record["recognised"]["colour"] == "red" and record["recognised"]["accepted"]
    assert record["requested"] == "red" and record["found"]


def test_discount_reliability_matches_the_balls_dataset():
    from nao_fusion.data import registry
    from nao_fusion.studies import colour_observations

    # not built by make test: the full set takes minutes to render
    if not registry.dataset_dir("balls").exists():
        pytest.skip("the balls dataset is not built here (make reproduce builds it)")
    obs = colour_observations.load_observations("balls")
    r = colour_observations.discount_reliability(obs, "hsv", fb.EPSILON)
    for camera, value in fb.DISCOUNT_RELIABILITY.items():
        assert r[camera] == pytest.approx(value, abs=5e-5)


def test_summary_rates_come_from_the_episode_rows():
    outcomes = [
        (True, True, True),
        (True, False, False),
        (False, True, False),
        (False, False, False),
    ]
    rows = _rows({"dempster": outcomes}, rules=("dempster",))
    summary = fb.summary_table(rows, n_boot=50).set_index(["method", "metric"])["value"]
    assert summary[("nao/dempster", "success")] == 0.5  # right ball, right "not found"
    assert summary[("nao/dempster", "wrong_ball")] == 0.25
    assert summary[("nao/dempster", "false_find_when_absent")] == 0.5


def _rows(outcomes, rules=("dempster", "cautious"), cams=("nao", "nao+ip")):
    """Episode rows from ``outcomes[rule] = [(present, found, correct), ...]`` (every camera set)."""
    rows = []
    for rule in rules:
        for seed, (present, found, correct) in enumerate(outcomes[rule]):
            for cam in cams:
                rows.append(
                    {
                        "episode": seed,
                        "method": f"{cam}/{rule}",
                        "cameras": cam,
                        "rule": rule,
                        "tau": 0.7,
                        "requested": "red",
                        "present": present,
                        "n_balls": 3,
                        "lighting": "daylight",
                        "found": found,
                        "correct": correct,
                        "wrong_ball": found and not correct,
                        "success": correct if present else not found,
                        "views": 3,
                        "time_s": 1.0,
                        "position_error_m": np.nan,
                        "betp_requested": np.nan,
                    }
                )
    return fb.episodes_table(rows)


def test_summary_cells_print_each_interval_and_say_none_where_no_episode_counts():
    """A method that never decides has no views to a decision: its cell says so (it printed
    "nan [nan, nan]"); every other cell is the value and interval of summary_table."""
    rows = _rows({"dempster": [(True, True, True)] * 4, "cautious": [(True, False, False)] * 4})
    summary = fb.summary_table(rows, n_boot=50)
    cells = fb.summary_cells(summary).set_index("method")
    assert list(cells.index) == sorted(summary["method"].unique())
    assert cells.loc["nao/cautious", "views_to_decision"] == "none (n = 0)"
    assert cells.loc["nao/dempster", "views_to_decision"] == "3.000 [3.000, 3.000]"
    assert cells.loc["nao/cautious", "success"] == "0.000 [0.000, 0.000]"
    assert not cells.map(lambda c: "nan" in c).any().any()
    with pytest.raises(ValueError, match="one τ"):
        fb.summary_cells(pd.concat([summary, summary.assign(tau=0.9)]))
    with pytest.raises(ValueError, match="summary_table"):
        fb.summary_cells(rows)


def test_rule_comparison_is_paired_and_says_inconclusive_when_the_interval_holds_zero():
    good, miss = (True, True, True), (True, False, False)
    # Dempster right in every episode, the cautious rule never: a clear difference
    clear = _rows({"dempster": [good] * 30, "cautious": [miss] * 30})
    table = fb.rule_comparison(clear, n_boot=200)
    assert set(table["rule"]) == {"cautious"} and set(table["against"]) == {"dempster"}
    table = table.set_index(["cameras", "metric"])
    assert table.loc[("nao", "success"), "value"] == -1.0
    assert table.loc[("nao", "success"), "verdict"] == "dempster better"
    assert table.loc[("nao", "success"), "n_differ"] == 30
    assert table.loc[("nao", "wrong_ball"), "verdict"] == "inconclusive"  # both 0: [0, 0]
    # one episode in thirty differs: the interval holds 0
    close = _rows({"dempster": [good] * 30, "cautious": [miss] + [good] * 29})
    row = fb.rule_comparison(close, n_boot=200).set_index(["cameras", "metric"])
    assert row.loc[("nao+ip", "success"), "ci_low"] < 0 <= row.loc[("nao+ip", "success"), "ci_high"]
    assert row.loc[("nao+ip", "success"), "verdict"] == "inconclusive"
    with pytest.raises(ValueError, match="against"):
        fb.rule_comparison(clear, against="pcr6")


def test_cautious_is_a_method_and_refuses_dogmatic_reliabilities():
    assert "cautious" in fb.RULES
    assert fb.Method(("nao", "ip"), "cautious") in fb.methods()
    setup = fb.episode_setup(2, "red")
    with pytest.raises(ValueError, match="reliability"):
        fb.decide(setup, [], fb.Method(("nao",), "cautious"), reliability={"nao": 1.0, "ip": 0.5})


def test_one_replay_for_every_tau_gives_the_traces_of_each_tau_alone():
    setup = fb.episode_setup(2, "red")
    views = fb.observe(setup, fb.quick_search_pattern())
    for method in (fb.Method(("nao", "ip"), "dempster"), fb.Method(("nao", "ip"), "cautious")):
        together = fb.decide_taus(setup, views, method, taus=fb.TAUS)
        for tau in fb.TAUS:
            alone = fb.decide(setup, views, method, tau=tau)
            got = together[tau]
            assert (got.stop_view, got.chosen) == (alone.stop_view, alone.chosen)
            assert len(got.betp) == len(alone.betp)
            for x, y in zip(got.betp, alone.betp, strict=True):
                np.testing.assert_array_equal(x, y)


@pytest.mark.skipif(
    not synthesis.espeak_available(), reason="espeak-ng is not installed (Debian package espeak-ng)"
)
def test_demo_asks_again_after_an_unintelligible_command_then_gives_up(tmp_path):
    # attempt 1: a seeded hiss (real PocketSphinx finds no registered phrase in it);
    # attempt 2: a good command
    noise = 0.05 * np.random.default_rng(0).standard_normal(int(1.5 * 16000))
    hiss = audio.write_wav(tmp_path / "hiss.wav", 16000, noise)
    rate, samples = synthesis.synthesise("find the red ball", "en-us", 175)
    good = audio.write_wav(tmp_path / "good.wav", rate, samples)
    out = tmp_path / "out"
    argv = ["demo", "find-ball", "--speech", str(hiss), "--speech", str(good)]
    assert cli.main([*argv, "--seed", "2", "--quick", "--out", str(out)]) == 0
    record = json.loads((out / "episode.json").read_text())
    first, second = record["attempts"]
    assert first["source"] == "hiss.wav" and not first["accepted"]
    assert first["reply"] == fb.ASK_AGAIN and first["confidence"] < 0.8
    assert second["source"] == "good.wav" and second["accepted"] and second["reply"] is None
    assert second["text"] == "find the red ball" and second["confidence"] >= 0.8
    assert record["recognised"] == {
        k: second[k] for k in ("text", "colour", "confidence", "accepted", "fit", "warp")
    }
    assert second["fit"] >= recognition.OUT_OF_GRAMMAR_FIT
    assert record["requested"] == "red" and record["found"]
    assert (out / "ask_again_1.wav").exists()
    # only hiss: asked again once, then "I did not understand", no search
    gave_up = tmp_path / "gave_up"
    argv = ["demo", "find-ball", "--speech", str(hiss), "--speech", str(hiss)]
    assert cli.main([*argv, "--out", str(gave_up)]) == 0
    record = json.loads((gave_up / "episode.json").read_text())
    assert [a["reply"] for a in record["attempts"]] == [fb.ASK_AGAIN, fb.GIVE_UP]
    assert record["answer"] == fb.GIVE_UP and record["requested"] is None
    assert not record["found"] and record["views"] == 0
    rate, spoken = audio.read_wav(gave_up / "answer.wav")
    assert spoken.size > 0.3 * rate


def test_listen_needs_an_utterance():
    with pytest.raises(ValueError, match="utterances"):
        fb.listen([])


def test_at_tau_keeps_one_threshold_and_names_a_missing_one():
    one = _rows({"dempster": [(True, True, True)] * 3, "cautious": [(True, False, False)] * 3})
    two = fb.episodes_table([*one.to_dict("records"), *one.assign(tau=0.9).to_dict("records")])
    kept = fb.at_tau(two, 0.7)
    assert len(kept) == len(one) and np.allclose(kept["tau"], 0.7)
    assert len(fb.at_tau(two, 0.9)) == len(one)
    with pytest.raises(ValueError, match="tau"):
        fb.at_tau(two, 0.8)


@pytest.mark.parametrize(
    "summary", [fb.at_tau, fb.summary_table, fb.fusion_gain, fb.rule_comparison]
)
def test_episode_summaries_name_a_table_that_is_not_episodes(summary):
    with pytest.raises(ValueError, match=r"episodes: expected the rows of run_episodes.*'tau'"):
        summary(pd.DataFrame({"episode": [0]}))
    with pytest.raises(ValueError, match="got 0 rows"):
        summary(fb.episodes_table([]))
    with pytest.raises(TypeError, match="episodes"):
        summary([{"episode": 0}])


def test_sweep_and_paired_figures_draw_every_interval():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from nao_fusion.plotting import find_ball as pfb

    good, miss = (True, True, True), (True, False, False)
    rows = _rows({"dempster": [good] * 20, "cautious": [miss] * 10 + [good] * 10})
    both = fb.episodes_table([*rows.to_dict("records"), *rows.assign(tau=0.9).to_dict("records")])
    summary = fb.summary_table(both, n_boot=50)
    fig = pfb.tau_sweep_figure(summary)
    # one error bar container per method and panel
    assert sum(len(ax.containers) for ax in fig.axes) == 2 * both["method"].nunique()
    plt.close(fig)
    gain = fb.fusion_gain(both, n_boot=50)
    rules = fb.rule_comparison(both, n_boot=50)
    fig = pfb.paired_figure(gain, rules, 0.7)
    labels = [t.get_text() for t in fig.axes[1].get_yticklabels()]
    assert labels == ["cautious − dempster, nao", "cautious − dempster, nao+ip"]
    plt.close(fig)
    with pytest.raises(ValueError, match="rules"):
        pfb.paired_figure(gain, rules.drop(columns="against"), 0.7)


def test_the_cautious_rule_does_not_accumulate_repeated_views_and_dempster_does():
    # the same ball, seen alike by NAO in five successive views: Denœux's cautious rule is
    # idempotent, so the fused BetP is that of the least discounted (newest) view, whatever
    # the number of views; Dempster's rule counts every view as new evidence
    setup = fb.episode_setup(2, "red")
    y_red = 1.0 + fb.colours.colour_index("red")  # the Sugeno constant of red
    views = [
        fb.View(
            k, 0.0, 0.0, float(k), detections=[fb.Detection("nao", k, 0, 0, 5, 1.0, 0.0, y_red)]
        )
        for k in range(5)
    ]
    k = fb.colours.colour_index("red")
    cautious = fb.decide(setup, views, fb.Method(("nao",), "cautious"), tau=1.0)
    dempster = fb.decide(setup, views, fb.Method(("nao",), "dempster"), tau=1.0)
    first = cautious.betp[0][0, k]
    r = fb.DISCOUNT_RELIABILITY["nao"]
    assert first == pytest.approx(r + (1 - r) / 9)  # one discounted certain detection
    assert [b[0, k] for b in cautious.betp] == pytest.approx([first] * 5)
    assert np.all(np.diff([b[0, k] for b in dempster.betp]) > 0)


def test_one_tracker_for_every_rule_gives_each_method_its_own_traces():
    setup = fb.episode_setup(4)
    views = fb.observe(setup, fb.quick_search_pattern())
    for cams in fb.CAMERA_SETS.values():
        shared = fb.decide_rules(setup, views, cams, fb.RULES)
        for rule in fb.RULES:
            alone = fb.decide_taus(setup, views, fb.Method(cams, rule))
            for tau in fb.TAUS:
                got, want = shared[rule][tau], alone[tau]
                assert (got.stop_view, got.chosen) == (want.stop_view, want.chosen)
                assert len(got.betp) == len(want.betp)
                for x, y in zip(got.betp, want.betp, strict=True):
                    np.testing.assert_array_equal(x, y)
    with pytest.raises(ValueError, match="cameras_used"):
        fb.decide_rules(setup, views, ("ip",), fb.RULES)
    with pytest.raises(ValueError, match="rules"):
        fb.decide_rules(setup, views, ("nao",), ())


def test_fit_groups_name_commands_then_sentences_per_grid_and_kind():
    """The groups of the out-of-grammar fit figure: every command fit per grid, then every
    sentence's fit per (grid, kind) in table order, under the names the figure shows."""
    from nao_fusion.plotting import find_ball as pfb

    sentences = pd.DataFrame(
        {
            "grid": ["tuning", "tuning", "held out"],
            "kind": ["near miss", "unrelated", "near miss"],
            "fit": [-1.0, -3.0, -1.5],
        }
    )
    fits = pfb.fit_groups({"tuning": [-0.2, -0.3], "held out": [-0.4]}, sentences, ", adapted")
    assert fits["group"].tolist() == [
        "commands, tuning voices, adapted",
        "commands, tuning voices, adapted",
        "commands, held-out voices, adapted",
        "near miss, tuning voices, adapted",
        "unrelated, tuning voices, adapted",
        "near miss, held-out voices, adapted",
    ]
    assert fits["fit"].tolist() == [-0.2, -0.3, -0.4, -1.0, -3.0, -1.5]
    with pytest.raises(ValueError, match="sentences"):
        pfb.fit_groups({}, sentences.drop(columns="kind"))
