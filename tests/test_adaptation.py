"""Tests of nao_fusion.speech.adaptation: the model as read, the features and senone scores
against PocketSphinx's own (its ``senlogdir`` scores are the oracle), and MLLR estimation
(the identity changes nothing; an estimate raises PocketSphinx's own likelihood of the
adaptation utterances)."""

from __future__ import annotations

import struct

import numpy as np
import pandas as pd
import pytest

from nao_fusion.speech import adaptation as ad
from nao_fusion.speech import recognition, synthesis

pytest.importorskip("pocketsphinx")

VOICE, SPEED = "en-gb-x-gbclan", 150  # a development voice whose brown is heard as blue


@pytest.fixture(scope="module")
def model():
    return ad.AcousticModel.load()


@pytest.fixture(scope="module")
def utterances():
    rec = recognition.Recogniser(warps=(1.0,))
    out = {}
    for text in (
        "nao please find the red ball",
        "find the green ball",
        "nao find the purple ball",
        "nao please find the brown ball",
    ):
        rate, samples = synthesis.synthesise(text, VOICE, SPEED)
        out[text] = rec.decoder_audio(samples, rate)
    return out


def test_the_model_is_the_wheels_ptm_model(model):
    assert model.means.shape == (42, 3, 128, 13)
    assert model.variances.shape == model.means.shape and model.variances.min() >= 1e-4
    assert model.log_weights.shape == (3, 128, model.senone_codebook.size)
    # every senone's weights are a distribution over its codebook, less what the 8-bit
    # quantisation rounds away
    total = np.exp(model.log_weights).sum(axis=1)
    assert total.min() > 0.9 and total.max() < 1.01
    # the context-independent senones come first, three per base phone
    ci = np.arange(126)
    assert np.array_equal(model.senone_codebook[ci], ci // 3)


def test_features_are_pocketsphinx_deltas_after_live_cmn():
    t = np.arange(20.0)
    cep = np.tile(t[:, None], (1, 13)) + 1.0
    cep[5, 0] = -1.0  # a frame of negative c0 is left as it is by live CMN
    mean = np.full(13, 1.0)
    f = ad.features(cep, mean)
    assert f.shape == (20, 3, 13)
    assert np.array_equal(f[:, 0][[4, 6]], cep[[4, 6]] - 1.0)
    assert np.array_equal(f[5, 0], cep[5])
    assert np.all(f[10:14, 1, 1] == 4.0)  # c_{t+2} − c_{t−2} on a ramp
    assert np.all(f[10:14, 2, 1] == 0.0)  # and no curvature
    assert f[0, 1, 1] == 2.0  # the first frame repeated at the edge: c_2 − c_0
    with pytest.raises(ValueError, match="cepstra"):
        ad.features(np.zeros((5, 12)), mean)
    with pytest.raises(ValueError, match="cmn_mean"):
        ad.features(cep, np.zeros(12))


def _pocketsphinx_senone_scores(pcm: bytes, text: str, tmp_path) -> np.ndarray:
    """PocketSphinx's own senone scores (every senone, every frame) of ``pcm`` decoded after a
    priming pass, as ``align`` reads it: (T, n_senone), its units, 0 = the frame's best."""
    import pocketsphinx

    decoder = pocketsphinx.Decoder(
        lm=None, loglevel="FATAL", senlogdir=str(tmp_path), compallsen=True
    )
    for word, phones in recognition.EXTRA_PRONUNCIATIONS.items():
        decoder.add_word(word, phones)
    recognition._prime(decoder, pcm)
    for old in tmp_path.glob("*.sen"):
        old.unlink()
    decoder.set_align_text(text)
    decoder.start_utt()
    decoder.process_raw(pcm, full_utt=True)
    decoder.end_utt()
    (log,) = tmp_path.glob("*.sen")
    data = log.read_bytes()
    offset = data.index(b"endhdr\n") + len(b"endhdr\n") + 4
    frames = []
    while offset < len(data):
        (n,) = struct.unpack_from("<h", data, offset)
        frames.append(np.frombuffer(data, "<i2", n, offset + 2))
        offset += 2 + 2 * n
    return np.array(frames, dtype=np.float64)


def test_senone_scores_agree_with_pocketsphinx(model, utterances, tmp_path):
    """The oracle: PocketSphinx's scores of the same frames. Ours use its features (read back
    by ``align``) and its top-4 densities; its weights are 8-bit and its sums integer, so
    agreement is to a few of its units (0.1 nats each), and only if the frames line up."""
    text = "nao please find the red ball"
    pcm = utterances[text]
    feats = ad.align(pcm, text).features
    theirs = _pocketsphinx_senone_scores(pcm, text, tmp_path)
    frames = [30, 100, 150, 200]

    def gaps(shift: int) -> np.ndarray:
        out = []
        for t in frames:
            ours = model.senone_log_likelihoods(feats[t + shift][None], top_n=4)[0]
            ours = (ours.max() - ours) / ad.NATS_PER_SENONE_UNIT
            best = np.argsort(theirs[t])[:50]  # the senones that matter to the search
            out.append(np.abs(ours[best] - theirs[t][best]))
        return np.concatenate(out)

    aligned = gaps(0)
    assert np.median(aligned) < 1.5 and aligned.max() < 8
    assert np.median(gaps(1)) > 5 * np.median(aligned)  # a frame off is seen


def test_mllr_file_round_trip_and_errors(tmp_path):
    rng = np.random.default_rng(3)
    t = ad.MllrTransform(rng.normal(size=(3, 13, 13)), rng.normal(size=(3, 13)))
    back = ad.MllrTransform.parse(t.write(tmp_path / "t.mllr").read_text())
    assert np.array_equal(back.A, t.A) and np.array_equal(back.b, t.b)
    assert not (tmp_path / "t.mllr.partial").exists()
    means = rng.normal(size=(2, 3, 4, 13))
    expected = np.einsum("fij,cfkj->cfki", t.A, means) + t.b[None, :, None, :]
    assert np.allclose(t.apply(means), expected)
    with pytest.raises(ValueError, match="one class"):
        ad.MllrTransform.parse("2 3 13")
    with pytest.raises(ValueError, match="numbers"):
        ad.MllrTransform.parse("1 3 x")


def test_identity_transform_changes_no_recognition(utterances, tmp_path):
    path = ad.MllrTransform.identity().write(tmp_path / "identity.mllr")
    pcm = utterances["nao please find the brown ball"]
    plain = recognition.Recogniser(warps=(1.0,)).phrase_scores(pcm)
    same = recognition.Recogniser(warps=(1.0,), mllr=path).phrase_scores(pcm)
    assert np.array_equal(plain, same)


def test_estimated_transform_raises_pocketsphinx_likelihood(model, utterances, tmp_path):
    """Estimated on three utterances of a voice, the transform makes their own phrases more
    likely to PocketSphinx (its N-best scores, not ours), and mends this voice's brown, heard
    as blue without it."""
    adapt = ["nao please find the red ball", "find the green ball", "nao find the purple ball"]
    stats = ad.MllrStatistics.zeros(model)
    for text in adapt:
        stats = stats + ad.MllrStatistics.of_alignment(ad.align(utterances[text], text), model)
    assert stats.frames > 600
    path = stats.transform(model).write(tmp_path / "voice.mllr")
    plain = recognition.Recogniser(warps=(1.0,))
    adapted = recognition.Recogniser(warps=(1.0,), mllr=path)
    phrases = [p for _, p in plain.phrases]
    for text in adapt:
        i = phrases.index(text)
        assert adapted.phrase_scores(utterances[text])[i] > plain.phrase_scores(utterances[text])[i]
    rate_pcm = utterances["nao please find the brown ball"]
    assert plain._rescored(rate_pcm).colour == "blue"
    assert adapted._rescored(rate_pcm).colour == "brown"


def test_statistics_are_additive_and_need_data(model, utterances):
    text = "find the green ball"
    one = ad.MllrStatistics.of_alignment(ad.align(utterances[text], text), model)
    two = one + one
    assert two.frames == 2 * one.frames
    assert np.allclose((two - one).first_order, one.first_order)
    # each frame's posterior sums to 1 in each of the three streams
    assert np.isclose(one.occupancy.sum(), 3 * one.frames)
    with pytest.raises(ValueError, match="too little adaptation data"):
        ad.MllrStatistics.zeros(model).transform(model)


def test_bad_input_is_named(utterances, tmp_path):
    pcm = utterances["find the green ball"]
    with pytest.raises(ValueError, match="text"):
        ad.align(pcm, "find the zzqx ball")
    with pytest.raises(ValueError, match="mllr"):
        recognition.Recogniser(mllr=tmp_path / "missing.mllr")
    (tmp_path / "bad.mllr").write_text("1 3 13 0.5")
    with pytest.raises(ValueError, match="mllr"):
        recognition.Recogniser(mllr=tmp_path / "bad.mllr")
    path = ad.MllrTransform.identity().write(tmp_path / "identity.mllr")
    with pytest.raises(ValueError, match="mllr"):
        recognition.Recogniser(method="grammar", mllr=path)


def test_a_written_model_decodes_as_pocketsphinx_does(model, utterances, tmp_path):
    """A copy of the model with the wheel's means decodes exactly as the wheel's model; with
    the means moved by a transform, as PocketSphinx's own ``-mllr`` application of it."""
    pcm = utterances["nao please find the brown ball"]
    copy = ad.write_model(model.means, tmp_path / "same")
    assert np.array_equal(ad._s3_gaussians(copy / "means"), model.means)
    assert not (tmp_path / "same.partial").exists()
    plain = recognition.Recogniser(warps=(1.0,)).phrase_scores(pcm)
    assert np.array_equal(
        recognition.Recogniser(warps=(1.0,), model=copy).phrase_scores(pcm), plain
    )

    text = "nao find the purple ball"
    stats = ad.MllrStatistics.of_alignment(ad.align(utterances[text], text), model)
    for other in ("nao please find the red ball", "find the green ball"):
        stats = stats + ad.MllrStatistics.of_alignment(ad.align(utterances[other], other), model)
    transform = stats.transform(model)
    by_pocketsphinx = recognition.Recogniser(
        warps=(1.0,), mllr=transform.write(tmp_path / "t.mllr")
    ).phrase_scores(pcm)
    moved = ad.write_model(transform.apply(model.means), tmp_path / "moved")
    by_copy = recognition.Recogniser(warps=(1.0,), model=moved).phrase_scores(pcm)
    seen = np.isfinite(by_pocketsphinx)
    assert np.array_equal(np.isfinite(by_copy), seen) and seen.sum() >= 3
    assert np.abs(by_copy[seen] - by_pocketsphinx[seen]).max() < 1e-3  # 0.0 here
    assert np.abs(by_copy[seen] - plain[seen]).max() > 50  # and the transform moves them


def test_map_means_against_a_loop_over_the_gaussians(model, utterances):
    text = "find the green ball"
    stats = ad.MllrStatistics.of_alignment(ad.align(utterances[text], text), model)
    prior = model.means + 0.5
    tau = 10.0
    got = stats.map_means(prior, tau)
    expected = np.empty_like(prior)
    for c, f, k in np.ndindex(*prior.shape[:3]):
        n = stats.occupancy[c, f, k]
        expected[c, f, k] = (tau * prior[c, f, k] + stats.first_order[c, f, k]) / (tau + n)
    assert np.allclose(got, expected)
    unseen = stats.occupancy < 1e-12
    assert unseen.any() and np.allclose(got[unseen], prior[unseen])
    # a Gaussian much occupied moves most of the way to the mean of its frames
    c, f, k = np.unravel_index(np.argmax(stats.occupancy), stats.occupancy.shape)
    frames_mean = stats.first_order[c, f, k] / stats.occupancy[c, f, k]
    assert np.abs(got[c, f, k] - frames_mean).max() < np.abs(prior[c, f, k] - frames_mean).max()
    with pytest.raises(ValueError, match="tau"):
        stats.map_means(prior, 0.0)
    with pytest.raises(ValueError, match="prior_means"):
        stats.map_means(prior[:2], tau)


def test_variance_scales_against_a_loop_over_the_frames(model, utterances):
    """h_fd = Σ_t Σ_k γ_tk (o_tfd − μ'_kfd)² / σ²_kfd / Σ_t Σ_k γ_tk, frame by frame."""
    texts = ("find the green ball", "nao find the purple ball")
    aligned = [ad.align(utterances[t], t) for t in texts]
    stats = sum(
        (ad.MllrStatistics.of_alignment(a, model, second_order=True) for a in aligned),
        ad.MllrStatistics.zeros(model, second_order=True),
    )
    plain = sum(
        (ad.MllrStatistics.of_alignment(a, model) for a in aligned), ad.MllrStatistics.zeros(model)
    )
    assert plain.second_order is None
    assert np.array_equal(plain.first_order, stats.first_order)  # the mean statistics as before
    for transform in (ad.MllrTransform.identity(), stats.transform(model)):
        moved = transform.apply(model.means)
        num, den = np.zeros((3, 13)), np.zeros(3)
        for a in aligned:
            for o, senone in zip(a.features, a.senones, strict=True):
                if senone < 0:
                    continue
                c = model.senone_codebook[senone]
                log_post = model.density_log_likelihoods(o[None], np.array([c]))[0]  # 3, K
                log_post = log_post + model.log_weights[:, :, senone]
                gamma = np.exp(log_post - log_post.max(-1, keepdims=True))
                gamma /= gamma.sum(-1, keepdims=True)
                for f in range(3):
                    sq = (o[f] - moved[c, f]) ** 2 / model.variances[c, f]  # K, 13
                    num[f] += gamma[f] @ sq
                    den[f] += gamma[f].sum()
        expected = num / den[:, None]
        assert np.allclose(stats.variance_scales(model, transform), expected, rtol=1e-6)
    # the mean transform brings the data nearer the means: smaller scales on the whole
    moved_scales = stats.variance_scales(model, stats.transform(model))
    assert moved_scales.mean() < stats.variance_scales(model, ad.MllrTransform.identity()).mean()


def test_second_order_sums_are_additive_and_never_mixed(model, utterances):
    text = "find the green ball"
    a = ad.align(utterances[text], text)
    with_second = ad.MllrStatistics.of_alignment(a, model, second_order=True)
    without = ad.MllrStatistics.of_alignment(a, model)
    assert np.allclose(
        (with_second + with_second - with_second).second_order, with_second.second_order
    )
    mask = np.zeros(model.means.shape[0], bool)
    mask[:5] = True
    assert not with_second.restricted(mask).second_order[5:].any()
    with pytest.raises(ValueError, match="second-order"):
        with_second + without
    with pytest.raises(ValueError, match="second-order"):
        without.variance_scales(model, ad.MllrTransform.identity())
    with pytest.raises(ValueError, match="no aligned frames"):
        ad.MllrStatistics.zeros(model, second_order=True).variance_scales(
            model, ad.MllrTransform.identity()
        )


def test_a_model_with_other_variances_decodes_with_them(model, utterances, tmp_path):
    pcm = utterances["nao please find the brown ball"]
    plain = recognition.Recogniser(warps=(1.0,)).phrase_scores(pcm)
    same = ad.write_model(model.means, tmp_path / "same", variances=model.variances)
    same_scores = recognition.Recogniser(warps=(1.0,), model=same).phrase_scores(pcm)
    seen = np.isfinite(plain)
    assert np.array_equal(np.isfinite(same_scores), seen)
    assert np.abs(same_scores[seen] - plain[seen]).max() < 1e-3  # the floor rounds nothing away
    wide = ad.write_model(model.means, tmp_path / "wide", variances=2 * model.variances)
    wide_scores = recognition.Recogniser(warps=(1.0,), model=wide).phrase_scores(pcm)
    both = np.isfinite(wide_scores) & seen
    assert both.any() and np.abs(wide_scores[both] - plain[both]).min() > 10  # every score moves
    for bad in (model.variances[:2], -model.variances, np.full_like(model.variances, np.nan)):
        with pytest.raises(ValueError, match="variances"):
            ad.write_model(model.means, tmp_path / "bad", variances=bad)
    assert not (tmp_path / "bad").exists()


def test_class_means_recover_one_affine_map_per_class(model):
    """Statistics made by a known affine map per class (every Gaussian's frames averaging
    A_c μ + b_c): each class's transform is recovered exactly, which no global one can."""
    rng = np.random.default_rng(5)
    classes = ad.broad_classes(model)
    assert [model.phones[i] for i in np.flatnonzero(classes == 0)] == ["+NSN+", "+SPN+", "SIL"]
    assert sum(classes == 1) == 15 and sum(classes == 2) == 24
    occupancy = rng.uniform(5.0, 10.0, size=model.means.shape[:3])
    target = np.empty_like(model.means)
    for value in range(3):
        mask = classes == value
        a = np.eye(13) + 0.05 * rng.normal(size=(3, 13, 13))
        b = rng.normal(size=(3, 13))
        target[mask] = ad.MllrTransform(a, b).apply(model.means[mask])
    stats = ad.MllrStatistics(occupancy, occupancy[..., None] * target, int(occupancy[:, 0].sum()))
    assert np.allclose(ad.class_means(stats, model), target, atol=1e-6)
    one_class = ad.class_means(stats, model, np.zeros(len(classes), int))
    assert np.allclose(one_class, stats.transform(model).apply(model.means))
    assert np.abs(one_class - target).max() > 0.1
    # a class short of data keeps the global transform
    few = ad.class_means(stats, model, min_frames=np.inf)
    assert np.allclose(few, one_class)
    with pytest.raises(ValueError, match="classes"):
        ad.class_means(stats, model, classes[:3])
    with pytest.raises(ValueError, match="codebooks"):
        stats.restricted(classes)


def test_bad_models_are_named(model, tmp_path):
    with pytest.raises(ValueError, match="means"):
        ad.write_model(model.means[:3], tmp_path / "short")
    bad = model.means.copy()
    bad[0, 0, 0, 0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        ad.write_model(bad, tmp_path / "nan")
    assert not any(tmp_path.iterdir())  # nothing half-written
    ad.write_model(model.means, tmp_path / "m")
    with pytest.raises(FileExistsError, match="directory"):
        ad.write_model(model.means, tmp_path / "m")
    (tmp_path / "m" / "sendump").unlink()
    with pytest.raises(ValueError, match=r"model: .*sendump"):
        recognition.Recogniser(model=tmp_path / "m")
    with pytest.raises(ValueError, match="model"):
        recognition.Recogniser(method="grammar", model=ad.model_dir())


@pytest.fixture(scope="module")
def small_trials():
    """The recogniser's trials of one voice, one speed, one carrier and three colours."""
    from nao_fusion.studies import speech_commands as sc

    grid = dict(voices=("en-us",), speeds=(175,), terms=("red", "purple", "brown"))
    grid["carriers"] = recognition.CARRIERS[:1]
    grid["settings"] = {sc.OURS: sc.SETTINGS[sc.OURS]}
    return sc.recognition_trials(**grid)


def test_adapted_trials_leave_each_command_out(small_trials):
    """The adapted protocol: one row per command of the recogniser, in its order; a command's
    transform comes from its voice's other commands only (changing one command's transcript
    changes the others' transforms, not its own). One task per voice: the table cannot depend
    on ``jobs`` more than ``recognition_trials`` can (tests/test_speech.py)."""
    from nao_fusion.studies import speech_commands as sc

    trials = small_trials
    one = sc.adapted_trials(trials)
    assert list(one.columns) == list(trials.columns) and set(one["setting"]) == {sc.ADAPTED}
    keys = ["voice", "speed_wpm", "carrier", "colour"]
    assert one[keys].equals(trials[keys].reset_index(drop=True))
    assert set(one["warp"]) == {1.0} and one["fit"].notna().all()
    warped = sc.adapted_trials(trials, under_chosen_warp=True)
    assert set(warped["setting"]) == {sc.ADAPTED + " under the chosen warp"}
    assert warped["warp"].tolist() == trials["warp"].tolist()  # the recogniser's own choice
    # the red command's own transcript does not enter its own transform
    wrong = trials.copy()
    red = (wrong["colour"] == "red").to_numpy()
    wrong.loc[red, "text"] = "find the green ball"
    changed = sc.adapted_trials(wrong)
    assert changed.loc[red, "fit"].equals(one.loc[red, "fit"])
    assert not changed.loc[~red, "fit"].equals(one.loc[~red, "fit"])
    with pytest.raises(ValueError, match="two commands"):
        sc.adapted_trials(trials[red])
    with pytest.raises(TypeError, match="trials"):
        sc.adapted_trials(trials.drop(columns="text"))


def test_grids_adapted_together_are_each_grid_adapted_alone(small_trials):
    """adapted_grids runs the voices of every grid in one pool; each grid's table is the one
    its own adapted_trials gives. A voice in two grids, or a grid that cannot be adapted, is
    refused before any work, naming it."""
    from nao_fusion.studies import speech_commands as sc

    other = sc.recognition_trials(
        voices=("en-gb",),
        speeds=(175,),
        carriers=recognition.CARRIERS[:1],
        terms=("blue", "pink"),
        settings={sc.OURS: sc.SETTINGS[sc.OURS]},
    )
    grids = {"first": small_trials, "second": other}
    together = sc.adapted_grids(grids)  # in this process: the order, not the pool, is tested
    assert list(together) == ["first", "second"]
    for name, trials in grids.items():
        pd.testing.assert_frame_equal(together[name], sc.adapted_trials(trials))
    with pytest.raises(ValueError, match="'en-us' in 'first' and 'again'"):
        sc.adapted_grids({"first": small_trials, "again": small_trials})
    with pytest.raises(ValueError, match="two commands") as refused:
        sc.adapted_grids({"first": small_trials, "short": other.iloc[:1]})
    assert "grids['short']" in str(refused.value.__notes__)
    with pytest.raises(TypeError, match="grids"):
        sc.adapted_grids({})


def test_adapted_sentences_outside_the_grammar_are_heard_on_all_the_voices_commands(
    small_trials, tmp_path
):
    """Sentences outside the grammar, heard adapted: the rows of out_of_grammar_trials, each
    heard as the recogniser with the transform of all the voice's commands (statistics
    aligned here, through the adaptation module, to the phrases kept) hears it; another
    transcript of one command moves what is heard."""
    from nao_fusion.studies import speech_commands as sc

    sentences = {"unrelated": ("hello there",), "near miss": ("find the white ball",)}
    heard = sc.adapted_out_of_grammar_trials(small_trials, speeds=(175,), sentences=sentences)
    plain = sc.out_of_grammar_trials(("en-us",), (175,), sentences)
    assert list(heard.columns) == list(plain.columns)
    keys = ["voice", "speed_wpm", "kind", "sentence"]
    assert heard[keys].equals(plain[keys]) and set(heard["warp"]) == {1.0}

    model = ad.AcousticModel.load()
    rec = recognition.Recogniser(warps=(1.0,))
    total = ad.MllrStatistics.zeros(model)
    for _, row in small_trials.iterrows():
        rate, samples = synthesis.synthesise(
            row["carrier"].replace("…", row["colour"]), "en-us", 175
        )
        aligned = ad.align(rec.decoder_audio(samples, rate), row["text"])
        total = total + ad.MllrStatistics.of_alignment(aligned, model)
    path = total.transform(model).write(tmp_path / "voice.mllr")
    oracle = recognition.Recogniser(warps=(1.0,), mllr=path)
    for _, row in heard.iterrows():
        rate, samples = synthesis.synthesise(row["sentence"], "en-us", 175)
        expected = oracle.recognise(samples, rate)
        assert row["fit"] == round(float(expected.fit), 4)
        assert row["accepted"] == expected.accepted and row["heard"] == expected.colour
    recognition.clear_decoders()

    wrong = small_trials.copy()
    wrong.loc[wrong["colour"] == "red", "text"] = "find the green ball"
    moved = sc.adapted_out_of_grammar_trials(wrong, speeds=(175,), sentences=sentences)
    assert not moved["fit"].equals(heard["fit"])
    with pytest.raises(ValueError, match="voices"):
        sc.adapted_out_of_grammar_trials(small_trials, voices=("en-gb",), sentences=sentences)
    with pytest.raises(ValueError, match="sentences"):
        sc.adapted_out_of_grammar_trials(small_trials, sentences={"unrelated": ()})


def test_sentences_outside_the_grammar_reuse_the_statistics_of_adapted_trials(
    small_trials, monkeypatch
):
    """After adapted_trials on the same trials, the sentences are heard with the statistics it
    summed (no command aligned again), and exactly as with statistics computed afresh."""
    from nao_fusion.studies import speech_commands as sc

    sentences = {"near miss": ("find the white ball",)}
    sc._VOICE_TOTALS.clear()
    fresh = sc.adapted_out_of_grammar_trials(small_trials, speeds=(175,), sentences=sentences)
    sc.adapted_trials(small_trials)
    assert len(sc._VOICE_TOTALS) == 1
    aligned = []
    monkeypatch.setattr(sc, "_voice_statistics", lambda *a: aligned.append(a) or ([], []))
    reused = sc.adapted_out_of_grammar_trials(small_trials, speeds=(175,), sentences=sentences)
    assert not aligned
    pd.testing.assert_frame_equal(reused, fresh)
    # other transcripts are other statistics: not taken from the memo
    wrong = small_trials.copy()
    wrong.loc[wrong["colour"] == "red", "text"] = "find the green ball"
    commands = sc._command_tuples(sc._adapted_commands(wrong))
    assert sc._statistics_key("en-us", commands) not in sc._VOICE_TOTALS


def test_goal_verdict_needs_the_whole_interval():
    from nao_fusion.studies import speech_commands as sc

    assert sc.goal_verdict(0.97, 0.951, 0.95).startswith("met")
    assert sc.goal_verdict(0.96, 0.90, 0.95).startswith("not established")
    assert sc.goal_verdict(0.90, 0.85, 0.95) == "not met"


def test_aligning_leaves_no_temporary_directory(tmp_path):
    """The aligner's cepstrum logs live in a temporary directory removed when the process ends."""
    import os
    import subprocess
    import sys

    script = (
        "from nao_fusion.speech import adaptation, recognition, synthesis\n"
        "rate, x = synthesis.synthesise('find the red ball', 'en-us', 175)\n"
        "pcm = recognition.Recogniser().decoder_audio(x, rate)\n"
        "assert adaptation.align(pcm, 'find the red ball').senones.max() >= 0\n"
    )
    env = {**os.environ, "TMPDIR": str(tmp_path)}
    subprocess.run([sys.executable, "-c", script], env=env, check=True, timeout=120)
    assert not list(tmp_path.glob("nao-fusion-mfc-*"))
