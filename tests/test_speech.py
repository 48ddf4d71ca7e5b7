"""Speech: WAV input at any rate, anti-aliased resampling, the grammar, recognition, typed errors."""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
import pytest
from scipy.io import wavfile

from nao_fusion.speech import audio, recognition, synthesis

needs_espeak = pytest.mark.skipif(
    not synthesis.espeak_available(),
    reason="espeak-ng is not installed (Debian package espeak-ng; `make system-deps` installs it)",
)


def _tone(freq: float, rate: int, seconds: float = 0.5) -> np.ndarray:
    t = np.arange(int(rate * seconds)) / rate
    return 0.5 * np.sin(2 * np.pi * freq * t)


def test_resampling_keeps_the_speech_band_and_removes_what_would_alias():
    rate = 44100
    kept = audio.resample_to(_tone(1000.0, rate), rate, 16000)
    # 11 kHz lies above the new Nyquist frequency (8 kHz): decimated without a filter it would
    # fold to 16 - 11 = 5 kHz, inside the speech band
    folded = audio.resample_to(_tone(11000.0, rate), rate, 16000)
    naive = _tone(11000.0, rate)[::1][np.round(np.arange(0, rate * 0.5, rate / 16000)).astype(int)]
    mid = slice(500, -500)
    assert kept.size == 8000
    assert np.sqrt(np.mean(kept[mid] ** 2)) == pytest.approx(0.5 / np.sqrt(2), rel=0.01)
    assert np.sqrt(np.mean(folded[mid] ** 2)) < 0.01  # at least 37 dB down
    assert np.sqrt(np.mean(naive**2)) > 0.3  # the alias that point sampling leaves


def test_read_wav_any_format_to_mono_float(tmp_path):
    x = _tone(440.0, 22050)
    stereo = np.stack([x, x], axis=1)
    path = tmp_path / "stereo.wav"
    wavfile.write(path, 22050, (stereo * 32767).astype(np.int16))
    rate, y = audio.read_wav(path)
    assert rate == 22050 and y.shape == x.shape
    assert np.max(np.abs(y - x)) < 1e-4
    wavfile.write(tmp_path / "float.wav", 48000, _tone(440.0, 48000).astype(np.float32))
    assert audio.read_wav(tmp_path / "float.wav")[0] == 48000


def test_bad_wav_files_are_typed_errors(tmp_path):
    with pytest.raises(audio.WavError, match="no file") as missing:
        audio.read_wav(tmp_path / "missing.wav")
    assert str(tmp_path / "missing.wav") in str(missing.value)  # the path as typed
    (tmp_path / "text.wav").write_text("not a wav file")
    with pytest.raises(audio.WavError, match="not a readable WAV"):
        audio.read_wav(tmp_path / "text.wav")
    wavfile.write(tmp_path / "short.wav", 16000, np.zeros(100, np.int16))
    with pytest.raises(audio.WavError, match="at least"):
        audio.read_wav(tmp_path / "short.wav")
    wavfile.write(tmp_path / "slow.wav", 4000, np.zeros(4000, np.int16))
    with pytest.raises(audio.WavError, match="8000 Hz"):
        audio.read_wav(tmp_path / "slow.wav")
    assert issubclass(audio.WavError, ValueError)


def test_bad_sample_arrays_are_typed_errors():
    """Samples given as arrays: NaN is refused wherever audio enters (it became silence, or
    NaN, before); 16-bit values passed as floats are refused by the recogniser, which would
    have clipped them to a square wave."""
    x = _tone(440.0, 16000)
    broken = x.copy()
    broken[100] = np.nan
    for call in (
        lambda: audio.resample_to(broken, 16000, 8000),
        lambda: audio.to_int16(broken),
        lambda: recognition.Recogniser().decoder_audio(broken, 16000),
    ):
        with pytest.raises(audio.WavError, match="samples: expected finite values"):
            call()
    with pytest.raises(audio.WavError, match=r"\[-1, 1\].*divide by 32768"):
        recognition.Recogniser().decoder_audio(x * 20000, 16000)
    with pytest.raises(ValueError, match="n: expected"):
        audio.noise_floor(-1, -60.0, 0)
    with pytest.raises(ValueError, match="level_dbfs"):
        audio.noise_floor(10, float("nan"), 0)


def test_grammar_holds_every_registered_phrase_and_pocketsphinx_parses_it():
    import pocketsphinx

    commands = recognition.registered_commands()
    grammar = recognition.jsgf_grammar(commands)
    assert len(commands) == 9
    for command in commands:
        for phrase in command.phrases:
            assert f" {phrase} " in grammar.replace("=", " ").replace(";", " ").replace("|", " ")
    decoder = pocketsphinx.Decoder(lm=None, loglevel="FATAL")
    decoder.add_word("nao", "N AW")
    assert decoder.parse_jsgf(grammar) is not None
    with pytest.raises(ValueError, match="colour"):
        recognition.Command("magenta", ("find the magenta ball",))


def test_silence_is_not_a_command():
    heard = recognition.Recogniser().recognise(np.zeros(16000), 16000)
    assert not heard.accepted


@needs_espeak
def test_a_synthesised_command_is_recognised_at_another_sample_rate(tmp_path):
    rate, samples = synthesis.synthesise("nao please find the purple ball", "en-us", 175)
    assert rate == 22050
    path = audio.write_wav(tmp_path / "command.wav", rate, samples)
    heard = recognition.Recogniser().recognise_wav(path)
    assert heard.colour == "purple" and heard.accepted
    assert heard.text == "nao please find the purple ball"
    assert heard.confidence == pytest.approx(
        sum(heard.posteriors.values())
        - sum(v for k, v in heard.posteriors.items() if k != "purple")
    )
    # the same command at 48 kHz (resampled with the anti-alias filter) is heard the same way
    up = audio.resample_to(samples, rate, 48000)
    assert recognition.Recogniser().recognise(up, 48000).colour == "purple"


@needs_espeak
def test_synthesis_is_deterministic_and_checks_its_arguments():
    a = synthesis.synthesise("find the red ball", "en-gb", 140)
    b = synthesis.synthesise("find the red ball", "en-gb", 140)
    assert a[0] == b[0] and np.array_equal(a[1], b[1])
    with pytest.raises(ValueError, match="speed_wpm"):
        synthesis.synthesise("find the red ball", speed_wpm=10)
    with pytest.raises(ValueError, match="text"):
        synthesis.synthesise("  ")


@needs_espeak
def test_an_utterance_whose_lattice_has_unreadable_paths_is_still_recognised():
    # "hello there" makes PocketSphinx's N-best iterator yield None among its paths
    rate, samples = synthesis.synthesise("hello there", "en-us", 175)
    heard = recognition.Recogniser().recognise(samples, rate)
    assert isinstance(heard, recognition.Recognition)
    assert 0.0 <= heard.confidence <= 1.0


@needs_espeak
def test_speech_outside_the_grammar_is_not_acted_on_though_its_confidence_is_high():
    """The confidence is a posterior over the registered phrases only, so "hello there" gets
    one of them, at a high confidence; its fit against a free phone loop gives it away."""
    rec = recognition.Recogniser()
    hello = rec.recognise(*reversed(synthesis.synthesise("hello there", "en-us", 140)))
    command = rec.recognise(*reversed(synthesis.synthesise("find the blue ball", "en-us", 140)))
    assert hello.confidence >= rec.threshold and not hello.accepted
    assert hello.fit < recognition.OUT_OF_GRAMMAR_FIT <= command.fit <= 0.1
    assert command.accepted and command.colour == "blue"
    assert command.as_dict()["fit"] == round(command.fit, 4)
    # without the fit test, the confidence alone would act on "hello there"
    lenient = recognition.Recogniser(out_of_grammar_fit=None)
    assert lenient.recognise(*reversed(synthesis.synthesise("hello there", "en-us", 140))).accepted
    with pytest.raises(ValueError, match="out_of_grammar_fit"):
        recognition.Recogniser(out_of_grammar_fit=0.5)


def test_the_out_of_grammar_threshold_bounds_the_commands_rejected():
    from nao_fusion.studies import speech_commands as sc

    fits = np.linspace(-2.0, -0.5, 200)
    chosen = sc.choose_out_of_grammar_fit(fits, max_rejected=0.01)
    assert (fits < chosen).sum() <= 2 and chosen == np.floor(fits[2] * 100) / 100
    assert sc.choose_out_of_grammar_fit(fits, max_rejected=0.0) == -2.0
    with pytest.raises(ValueError, match="fits"):
        sc.choose_out_of_grammar_fit([np.nan, -1.0])
    with pytest.raises(ValueError, match="max_rejected"):
        sc.choose_out_of_grammar_fit(fits, max_rejected=1.0)
    lost = sc.rejected_by_fit({"tuning": fits, "none": fits + 5.0}, chosen).set_index("grid")
    assert lost.loc["tuning", "rejected_by_fit"] == (fits < chosen).mean()
    assert lost.loc["none", "rejected_by_fit"] == 0 and lost.loc["none", "ci_high"] > 0
    assert lost.loc["tuning", "commands"] == 200


def test_paired_acceptance_counts_each_utterance_once_against_a_loop():
    """The paired counts against a brute-force loop over the utterances, on random
    acceptances in a shuffled order of ``b``; mismatched utterances are refused."""
    from nao_fusion.studies import speech_commands as sc

    rng = np.random.default_rng(7)
    keys = [
        (g, v, s, k, t)
        for g in ("tuning", "held out")
        for v in ("en-us", "en-gb")
        for s in (140, 175)
        for k, t in (("unrelated", "stop"), ("near miss", "find the ball"))
    ]
    columns = ["grid", "voice", "speed_wpm", "kind", "sentence"]
    a = pd.DataFrame(keys, columns=columns).assign(accepted=rng.random(len(keys)) < 0.5)
    b = a.assign(accepted=rng.random(len(keys)) < 0.5).sample(frac=1.0, random_state=3)
    got = sc.paired_acceptance(a, b).set_index("grid")
    assert list(got.index) == ["tuning", "held out"]  # the order of a
    accepted_b = {tuple(r[:-1]): r[-1] for r in b.itertuples(index=False)}
    for grid in ("tuning", "held out"):
        rows = [r for r in a.itertuples(index=False) if r.grid == grid]
        pairs = [(bool(r.accepted), bool(accepted_b[tuple(r)[:-1]])) for r in rows]
        assert got.loc[grid, "n"] == len(rows)
        assert got.loc[grid, "accepted_a"] == sum(x for x, _ in pairs)
        assert got.loc[grid, "accepted_b"] == sum(y for _, y in pairs)
        assert got.loc[grid, "only_a"] == sum(x and not y for x, y in pairs)
        assert got.loc[grid, "only_b"] == sum(y and not x for x, y in pairs)
        share = (got.loc[grid, "only_a"] - got.loc[grid, "only_b"]) / len(rows)
        assert got.loc[grid, "difference"] == pytest.approx(share)
        assert got.loc[grid, "ci_low"] <= share <= got.loc[grid, "ci_high"]
    by_kind = sc.paired_acceptance(a, b, by=("grid", "kind"))
    assert len(by_kind) == 4 and by_kind["only_a"].sum() == got["only_a"].sum()
    with pytest.raises(ValueError, match="same utterances"):
        sc.paired_acceptance(a, b.iloc[1:])
    with pytest.raises(ValueError, match="one row per utterance"):
        sc.paired_acceptance(pd.concat([a, a.iloc[:1]]), b)
    with pytest.raises(ValueError, match="columns"):
        sc.paired_acceptance(a.drop(columns="accepted"), b)


@needs_espeak
def test_recognition_does_not_depend_on_what_was_heard_before():
    # PocketSphinx carries its cepstral-mean estimate across utterances; the recogniser
    # must not: the same audio scores the same after any other utterance
    rec = recognition.Recogniser()
    pink = synthesis.synthesise("nao find the pink ball", "en-us+f3", 175)
    red = synthesis.synthesise("find the red ball", "en-gb", 140)

    def scores(rate, samples):
        from nao_fusion.speech import audio as a

        y = a.resample_to(np.asarray(samples, float), rate, recognition.MODEL_RATE_HZ)
        return rec.phrase_scores(a.to_int16(y + a.noise_floor(y.size, -60.0, 0)).tobytes())

    first = scores(*pink)
    scores(*red)
    recognition._forget()  # decode again, not from the recogniser's memory of its passes
    again = scores(*pink)
    assert np.isfinite(first).any()
    np.testing.assert_array_equal(first, again)


@needs_espeak
def test_a_pass_does_not_depend_on_the_utterance_heard_before():
    # one priming pass did not always wash out what the utterance before left in the front
    # end (seen: this phone loop's score moved by 0.1 nats); each utterance starts afresh
    rec = recognition.Recogniser()
    rate, samples = synthesis.synthesise("find the red ball", "en-us", 175)
    command = rec.decoder_audio(samples, rate)
    rate, samples = synthesis.synthesise("nao please find the purple ball", "en-us+f3", 140)
    other = rec.decoder_audio(samples, rate)
    decoder = recognition._decoder(True, 1.12)
    recognition._prime(decoder, command)
    first = recognition._phone_loop_score(decoder, command)
    recognition._prime(decoder, other)
    recognition._prime(decoder, command)
    assert recognition._phone_loop_score(decoder, command) == first


@needs_espeak
def test_trials_do_not_depend_on_the_number_of_workers():
    from nao_fusion.studies import speech_commands as sc

    grid = dict(voices=("en-us", "en-gb"), speeds=(175,), terms=("red", "purple"))
    grid["carriers"] = recognition.CARRIERS[:1]
    one = sc.recognition_trials(**grid, jobs=1)
    two = sc.recognition_trials(**grid, jobs=2)
    assert len(one) == 2 * 2 * len(sc.SETTINGS)
    assert one.equals(two)


@needs_espeak
def test_the_warp_search_keeps_the_warp_whose_phone_loop_scores_best():
    """VTLN: the utterance is decoded under the warp of best free-phone-loop likelihood, and
    then recognised exactly as a recogniser fixed at that warp would recognise it."""
    rate, samples = synthesis.synthesise("nao find the brown ball", "en-us+f4", 190)
    rec = recognition.Recogniser()
    heard = rec.recognise(samples, rate)
    assert heard.warp in recognition.WARPS and heard.as_dict()["warp"] == heard.warp
    # the phone loop of every warp, scored as a single-warp decode scores it
    pcm = rec.decoder_audio(samples, rate)
    loops = []
    for warp in recognition.WARPS:
        decoder = recognition._decoder(True, warp)
        recognition._decode(decoder, pcm, rec.grammar)
        loops.append(recognition._phone_loop_score(decoder, pcm))
    assert len(set(loops)) > 1  # the warp changes what the front end sees
    assert heard.warp == recognition.WARPS[int(np.argmax(loops))] == rec.best_warp(pcm)
    fixed = recognition.Recogniser(warps=(heard.warp,)).recognise(samples, rate)
    assert (fixed.colour, fixed.confidence, fixed.fit) == (
        heard.colour,
        heard.confidence,
        heard.fit,
    )
    assert recognition.Recogniser(warps=(1.0,)).recognise(samples, rate).warp == 1.0


@needs_espeak
def test_warp_scores_are_every_warps_phrase_scores_and_phone_loop():
    rate, samples = synthesis.synthesise("find the purple ball", "en-us+f3", 175)
    rec = recognition.Recogniser(warps=(0.92, 1.0, 1.08))
    pcm = rec.decoder_audio(samples, rate)
    scores, loops, frames = rec.warp_scores(pcm)
    assert scores.shape == (3, len(rec.phrases)) and loops.shape == (3,) and frames > 0
    assert rec.warps[int(np.argmax(loops))] == rec.best_warp(pcm)
    for k, warp in enumerate(rec.warps):
        recognition._forget()  # a fresh decode at that warp alone
        fixed = recognition.Recogniser(warps=(warp,))
        np.testing.assert_array_equal(
            fixed._aligned(pcm, phone_loop=False, warp=warp)[0], scores[k]
        )
    heard = rec.recognise(samples, rate)
    kept = [p for _, p in rec.phrases].index(heard.text)
    k = rec.warps.index(heard.warp)
    assert heard.fit == pytest.approx((scores[k, kept] - loops[k]) / frames)


def test_phrase_phones_count_the_dictionary_pronunciations():
    rec = recognition.Recogniser(recognition.registered_commands(("red", "purple")))
    phones = dict(zip([p for _, p in rec.phrases], rec.phrase_phones(), strict=True))
    # F AY N D · DH AH · R EH D · B AO L; "nao" is N AW; purple is P ER P AH L
    assert phones["find the red ball"] == 12
    assert phones["nao find the red ball"] == 14
    assert phones["nao please find the purple ball"] == 20


@needs_espeak
def test_the_warp_search_does_not_depend_on_what_was_heard_before():
    rec = recognition.Recogniser()
    pink = synthesis.synthesise("find the pink ball", "en-us+f3", 175)
    red = synthesis.synthesise("find the red ball", "en-gb", 140)
    first = rec.recognise(pink[1], pink[0])
    rec.recognise(red[1], red[0])
    recognition._forget()  # decode again, not from the recogniser's memory of its passes
    again = rec.recognise(pink[1], pink[0])
    assert first == again
    # the unwarped setting shares the warp search's passes at α = 1, with the same result
    unwarped = recognition.Recogniser(warps=(1.0,)).recognise(pink[1], pink[0])
    recognition._forget()
    assert recognition.Recogniser(warps=(1.0,)).recognise(pink[1], pink[0]) == unwarped


def test_bad_warps_are_typed_errors():
    for bad in [(), (3.0,), (1.0, 1.0), (0.1, 1.0)]:
        with pytest.raises(ValueError, match="warps"):
            recognition.Recogniser(warps=bad)
    with pytest.raises(TypeError, match="warps"):
        recognition.Recogniser(warps=("fast",))
    with pytest.raises(TypeError, match="warps"):
        recognition.Recogniser(warps=None)


def test_settings_are_compared_paired_with_groups_resampled_whole():
    import pandas as pd

    from nao_fusion.studies import speech_commands as sc

    rows = []
    for voice, colour, carrier in itertools.product(("v1", "v2"), ("red", "blue"), ("c1", "c2")):
        for setting in ("a", "b"):
            correct = setting == "a" or colour == "red"  # b is wrong on every blue command
            rows.append(
                dict(
                    setting=setting,
                    voice=voice,
                    speed_wpm=175,
                    carrier=carrier,
                    colour=colour,
                    correct=correct,
                )
            )
    trials = pd.DataFrame(rows)
    out = sc.paired_settings(trials, "a", "b", n_boot=200)
    assert (out["n"], out["groups"], out["fixed"], out["broken"]) == (8, 4, 4, 0)
    assert out["rate_a"] == 1.0 and out["rate_b"] == 0.5 and out["difference"] == 0.5
    assert out["ci_low"] <= 0.5 <= out["ci_high"]
    with pytest.raises(ValueError, match="settings"):
        sc.paired_settings(trials, "a", "c")
    with pytest.raises(ValueError, match="two different settings"):
        sc.paired_settings(trials, "a", "a")


def test_bad_speeds_are_named_before_any_work():
    from nao_fusion.studies import speech_commands as sc

    for speeds in (("fast",), (500,), (), 140, (True,)):
        with pytest.raises(ValueError, match="speeds"):
            sc.out_of_grammar_trials(("en-us",), speeds)
        with pytest.raises(ValueError, match="speeds"):
            sc.recognition_trials(("en-us",), speeds)


def test_bad_grids_are_named_before_any_work():
    """A bare string is one name, not its letters: terms="red" ran the colours "r", "e" and
    "d" without an error, voices="en-us" failed on the voice "e"."""
    from nao_fusion.studies import speech_commands as sc

    for kwargs, match in (
        ({"voices": "en-us"}, "voices: expected a sequence of names, got the string 'en-us'"),
        ({"terms": "red"}, "terms: expected a sequence of names"),
        ({"terms": ("red", "magenta")}, r"terms: expected names among .*\['magenta'\]"),
        ({"carriers": ("find the ball",)}, r"carriers: expected phrases with a \{colour\} slot"),
        ({"voices": ()}, "voices: expected a non-empty sequence"),
    ):
        with pytest.raises(ValueError, match=match):
            sc.recognition_trials(**{"voices": ("en-us",), "speeds": (175,), **kwargs})
    with pytest.raises(ValueError, match="voices: expected a sequence of names"):
        sc.out_of_grammar_trials("en-us", (175,))
