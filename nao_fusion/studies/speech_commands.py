"""How well the robot hears "find the <colour> ball": synthesised commands, measured per colour.

Thesis Appendix B.1 (title only): commands are registered beforehand and the one of highest
confidence is kept; no recognition rate is available. Here every registered command is
spoken by espeak-ng (:mod:`nao_fusion.speech.synthesis`) in several voices and speeds,
standing in for several people, and recognised by each recogniser setting
(:data:`SETTINGS`). The **test grid** is 9 colours × 3 voices × 2 speeds × the carrier
phrases; a **held-out grid** (3 other voices, 2 other speeds) checks the settings on voices
that were not listened to while they were designed (docs/design.md §4.33).
"""

from __future__ import annotations

import collections
import itertools

import numpy as np
import pandas as pd

from nao_fusion.core import colours
from nao_fusion.core.scalars import is_whole_number
from nao_fusion.speech import recognition, synthesis
from nao_fusion.studies._names import checked_names

__all__ = [
    "ADAPTED",
    "HELD_OUT_SPEEDS",
    "HELD_OUT_VOICES",
    "OURS",
    "OUT_OF_GRAMMAR",
    "SETTINGS",
    "SPEEDS",
    "VOICES",
    "adapted_grids",
    "adapted_out_of_grammar_trials",
    "adapted_trials",
    "choose_out_of_grammar_fit",
    "goal_verdict",
    "out_of_grammar_rates",
    "out_of_grammar_trials",
    "paired_acceptance",
    "paired_settings",
    "proportion_interval",
    "rates",
    "recognition_trials",
    "rejected_by_fit",
]

#: Test voices: American male, British male, American female (espeak-ng voice names).
VOICES: tuple[str, ...] = ("en-us", "en-gb", "en-us+f3")
#: Test speeds (words per minute): slow and espeak-ng's default.
SPEEDS: tuple[int, ...] = (140, 175)
#: Voices and speeds never listened to while the settings were chosen.
HELD_OUT_VOICES: tuple[str, ...] = ("en-us-nyc", "en-gb-x-gbcwmd", "en-us+f4")
HELD_OUT_SPEEDS: tuple[int, ...] = (130, 190)

#: The name of our setting in :data:`SETTINGS` (the default
#: :class:`~nao_fusion.speech.recognition.Recogniser`).
OURS = "N-best posterior + VTLN (ours)"

#: The speaker-adapted setting of :func:`adapted_trials` (docs/design.md §4.56): the N-best
#: posterior on the model adapted to the voice by one MLLR transform, estimated without
#: labels on the voice's other commands.
ADAPTED = "N-best posterior + MLLR per voice"

#: Recogniser settings compared: the naive grammar search, the same with a noise floor, the
#: N-best posteriors over the registered phrases (noise floor, wide beams) without and with
#: vocal-tract length normalisation (:data:`~nao_fusion.speech.recognition.WARPS`): ours.
SETTINGS: dict[str, dict] = {
    "grammar search (naive)": {"method": "grammar", "noise_dbfs": None},
    "grammar search + noise floor": {"method": "grammar", "noise_dbfs": -60.0},
    "N-best posterior": {"method": "rescored", "warps": (1.0,)},
    OURS: {"method": "rescored"},
}


def _trials_of(item: tuple) -> list[dict]:
    """The rows of one (voice, speed): every carrier × term, recognised by every setting."""
    voice, speed, carriers, terms, settings = item
    recognisers = {name: recognition.Recogniser(**kw) for name, kw in settings.items()}
    rows = []
    for carrier, term in itertools.product(carriers, terms):
        rate, samples = synthesis.synthesise(carrier.format(colour=term), voice, int(speed))
        for name, rec in recognisers.items():
            heard = rec.recognise(samples, rate)
            rows.append(
                _trial_row(name, voice, speed, carrier.replace("{colour}", "…"), term, heard)
            )
    return rows


def _trial_row(
    setting: str, voice: str, speed, carrier: str, colour: str, heard: recognition.Recognition
) -> dict:
    """One row of :func:`recognition_trials` (``carrier`` with "…" for the colour)."""
    return {
        "setting": setting,
        "voice": voice,
        "speed_wpm": int(speed),
        "carrier": carrier,
        "colour": colour,
        "heard": heard.colour,
        "confidence": round(float(heard.confidence), 4),
        "accepted": bool(heard.accepted),
        "correct": heard.colour == colour,
        "accepted_wrong": bool(heard.accepted and heard.colour != colour),
        "fit": _fit(heard),
        "warp": heard.warp,
        "text": heard.text,
    }


def _fit(heard: recognition.Recognition) -> float:
    """The recognition's fit (nats per frame), NaN where it is not measured."""
    return np.nan if heard.fit is None else round(float(heard.fit), 4)


def _checked_speeds(speeds) -> tuple[int, ...]:
    """``speeds`` checked before any work: a non-empty sequence of whole words per minute in
    espeak-ng's range, [80, 450] (:func:`nao_fusion.speech.synthesis.synthesise`)."""
    try:
        values = tuple(speeds)
    except TypeError:
        values = None
    if not values or not all(is_whole_number(v) and 80 <= v <= 450 for v in values):
        raise ValueError(f"speeds: expected words per minute in [80, 450], got {speeds!r}")
    return tuple(int(v) for v in values)


def recognition_trials(
    voices=VOICES,
    speeds=SPEEDS,
    carriers=recognition.CARRIERS,
    settings: dict | None = None,
    terms=colours.COLOURS,
    *,
    jobs: int | None = 1,
) -> pd.DataFrame:
    """Synthesise every command and recognise it with every setting.

    A recognition is a function of its utterance alone (PocketSphinx's state is not carried
    from one utterance to the next, :mod:`nao_fusion.speech.recognition`), so the trials
    can be spread over ``jobs`` worker processes (one task per voice and speed) and the
    table does not depend on ``jobs``.

    Returns
    -------
    DataFrame
        One row per (setting, voice, speed, carrier, colour): ``setting``, ``voice``,
        ``speed_wpm``, ``carrier``, ``colour``, ``heard`` (recognised colour or None),
        ``confidence``, ``accepted``, ``correct`` (heard == colour), ``accepted_wrong``,
        ``fit``, ``warp`` and ``text`` (the phrase kept, None if none;
        :class:`~nao_fusion.speech.recognition.Recognition`); in the order voice, speed,
        carrier, colour, setting.
    """
    from nao_fusion.data.registry import run_jobs

    settings = dict(SETTINGS if settings is None else settings)
    for kw in settings.values():
        recognition.Recogniser(**kw)  # a bad setting fails here, named, before any work
    voices = checked_names(voices, "voices")
    terms = checked_names(terms, "terms", colours.COLOURS)
    carriers = checked_names(carriers, "carriers")
    if any("{colour}" not in c for c in carriers):
        raise ValueError(f"carriers: expected phrases with a {{colour}} slot, got {carriers}")
    items = [
        (voice, speed, carriers, terms, settings)
        for voice, speed in itertools.product(voices, _checked_speeds(speeds))
    ]
    groups = run_jobs(_trials_of, items, jobs=jobs, progress=False, desc="speech", unit="voice")
    columns = [
        "setting",
        "voice",
        "speed_wpm",
        "carrier",
        "colour",
        "heard",
        "confidence",
        "accepted",
        "correct",
        "accepted_wrong",
        "fit",
        "warp",
        "text",
    ]
    return pd.DataFrame([r for g in groups for r in g], columns=columns)


def _voice_statistics(
    voice: str, commands, model, *, second_order: bool = False
) -> tuple[list, list]:
    """Each of a voice's commands synthesised, and its MLLR statistics: the utterance aligned
    to the phrase the recogniser kept (no statistics where it kept none).

    ``commands`` are ``(speed, carrier, colour, text, warp)``; returns the ``(samples,
    rate)`` of each and its :class:`~nao_fusion.speech.adaptation.MllrStatistics` (with
    second-order sums if ``second_order``, for a variance transform)."""
    from nao_fusion.speech import adaptation

    plain = recognition.Recogniser(warps=(1.0,))
    audio, stats = [], []
    for speed, carrier, colour, text, warp in commands:
        rate, samples = synthesis.synthesise(carrier.replace("…", colour), voice, int(speed))
        audio.append((samples, rate))
        # nothing heard: nothing to learn from
        s = adaptation.MllrStatistics.zeros(model, second_order=second_order)
        if isinstance(text, str):
            pcm = plain.decoder_audio(samples, rate)
            aligned = adaptation.align(pcm, text, warp=warp)
            s = adaptation.MllrStatistics.of_alignment(aligned, model, second_order=second_order)
        stats.append(s)
    return audio, stats


#: Each voice's MLLR statistics summed over its commands, as :func:`adapted_trials` last
#: accumulated them in this process, by :func:`_statistics_key`: so that
#: :func:`adapted_out_of_grammar_trials` on the same trials does not align the same commands
#: again (about 15 s per voice of 54 commands). A few entries: one per voice of a grid.
_VOICE_TOTALS: collections.OrderedDict = collections.OrderedDict()
_VOICE_TOTALS_KEPT = 12


def _statistics_key(voice: str, commands: list[tuple]) -> tuple:
    """What a voice's statistics depend on: the voice, and each command's (speed, carrier,
    colour, transcript or None, warp)."""
    return voice, tuple((*c[:3], c[3] if isinstance(c[3], str) else None, c[4]) for c in commands)


def _adapted_of(item: tuple) -> tuple[list[dict], object]:
    """One voice's commands, each recognised on the model adapted to the voice's others;
    with the statistics of all of them, summed."""
    import tempfile
    from pathlib import Path

    from nao_fusion.speech import adaptation

    voice, commands, setting = item
    model = adaptation.AcousticModel.load()
    audio, stats = _voice_statistics(voice, commands, model)
    total = sum(stats, adaptation.MllrStatistics.zeros(model))
    rows = []
    with tempfile.TemporaryDirectory(prefix="nao-fusion-mllr-") as tmp:
        for i, (speed, carrier, colour, _, warp) in enumerate(commands):
            path = (total - stats[i]).transform(model).write(Path(tmp) / f"{i}.mllr")
            heard = recognition.Recogniser(warps=(warp,), mllr=path).recognise(*audio[i])
            recognition.clear_decoders()  # one transform per command: never reused
            rows.append(_trial_row(setting, voice, speed, carrier, colour, heard))
    return rows, total


def _adapted_commands(trials: pd.DataFrame, under_chosen_warp: bool = False) -> pd.DataFrame:
    """The rows of :data:`OURS` in ``trials``, checked for adaptation (at least two
    commands per voice), with the warp each is aligned and heard under."""
    if not isinstance(trials, pd.DataFrame) or "text" not in trials:
        raise TypeError("trials: expected the DataFrame of recognition_trials")
    ours = trials[trials["setting"] == OURS]
    counts = ours.groupby("voice", sort=False).size()
    if ours.empty or (counts < 2).any():
        raise ValueError(
            f"trials: expected the setting {OURS!r} with at least two commands per voice"
        )
    return ours.assign(warp=ours["warp"] if under_chosen_warp else 1.0)


def _command_tuples(group: pd.DataFrame) -> list[tuple]:
    """``(speed, carrier, colour, text, warp)`` of every command of ``group``."""
    keys = ["speed_wpm", "carrier", "colour", "text", "warp"]
    return [tuple(r) for r in group[keys].itertuples(index=False)]


def adapted_trials(
    trials: pd.DataFrame, *, under_chosen_warp: bool = False, jobs: int | None = 1
) -> pd.DataFrame:
    """Every command of ``trials`` recognised again, on the model adapted to its voice.

    Speaker adaptation without labels, leave one out (docs/design.md §4.56): the phrase
    :data:`OURS` kept for each command is its transcript; each command's utterance is
    aligned to it and its MLLR statistics accumulated
    (:mod:`nao_fusion.speech.adaptation`); each command is then recognised by the N-best
    posterior (no warps) on the model moved by the transform of **the same voice's other
    commands** (all speeds). So a rate is that of a robot that has heard this user's other
    commands; no true colour is used. One task per voice, so the table does not depend on
    ``jobs``. The confidence and fit thresholds are the recogniser's.

    Parameters
    ----------
    trials : DataFrame
        :func:`recognition_trials` with the setting :data:`OURS`; every voice with at least
        two commands.
    under_chosen_warp : bool
        Align and recognise each command under the frequency warp :data:`OURS` chose for it
        instead of unwarped: a variant measured in ``tools/speech_mllr.py`` and not adopted
        (setting ``ADAPTED + " under the chosen warp"``).

    Returns
    -------
    DataFrame
        The columns of :func:`recognition_trials`, setting :data:`ADAPTED`, one row per
        command of :data:`OURS`, in its order.
    """
    from nao_fusion.data.registry import run_jobs

    ours = _adapted_commands(trials, under_chosen_warp)
    setting = ADAPTED + (" under the chosen warp" if under_chosen_warp else "")
    items = [
        (voice, _command_tuples(group), setting)
        for voice, group in ours.groupby("voice", sort=False)
    ]
    results = run_jobs(_adapted_of, items, jobs=jobs, progress=False, desc="speech", unit="voice")
    for (voice, commands, _), (_, total) in zip(items, results, strict=True):
        key = _statistics_key(voice, commands)
        _VOICE_TOTALS[key] = total
        _VOICE_TOTALS.move_to_end(key)
    while len(_VOICE_TOTALS) > _VOICE_TOTALS_KEPT:
        _VOICE_TOTALS.popitem(last=False)
    # back in the order of the trials (voice, speed, carrier, colour)
    groups = [g for g, _ in results]
    rows = {(r["voice"], r["speed_wpm"], r["carrier"], r["colour"]): r for g in groups for r in g}
    order = ours[["voice", "speed_wpm", "carrier", "colour"]].itertuples(index=False)
    return pd.DataFrame([rows[tuple(k)] for k in order], columns=list(trials.columns))


def adapted_grids(grids: dict, *, jobs: int | None = 1) -> dict[str, pd.DataFrame]:
    """:func:`adapted_trials` of every grid, the voices of all of them in one pool of workers.

    A voice's adapted rows depend on that voice's commands alone, so running the grids
    together gives each grid's table exactly as its own call would. One call keeps both
    workers busy to the end and starts them once: the six voices of two three-voice grids
    take three rounds on two workers, where a call per grid takes two rounds each.

    Parameters
    ----------
    grids : dict
        Grid name → :func:`recognition_trials` table; no voice in two grids.
    jobs : int or None
        Worker processes (:func:`nao_fusion.data.registry.run_jobs`).

    Returns
    -------
    dict
        Grid name → its :func:`adapted_trials` table (fresh index), in the order of ``grids``.
    """
    if not isinstance(grids, dict) or not grids:
        raise TypeError("grids: expected a non-empty dict of grid name -> trials DataFrame")
    owner: dict[str, str] = {}
    for name, trials in grids.items():
        try:  # each grid checked, and named, before any work
            _adapted_commands(trials)
        except (TypeError, ValueError) as error:
            error.add_note(f"in grids[{name!r}]")
            raise
        for voice in dict.fromkeys(trials["voice"]):
            if voice in owner:
                raise ValueError(
                    f"grids: expected each voice in one grid, got {voice!r} in "
                    f"{owner[voice]!r} and {name!r}"
                )
            owner[voice] = name
    both = adapted_trials(pd.concat(list(grids.values()), ignore_index=True), jobs=jobs)
    grid_of = both["voice"].map(owner)
    return {name: both[grid_of == name].reset_index(drop=True) for name in grids}


#: Sentences outside the grammar, by kind: unrelated speech, and near misses that share the
#: carrier phrase or a colour word with the commands. Our choice (thesis: not available).
OUT_OF_GRAMMAR: dict[str, tuple[str, ...]] = {
    "unrelated": ("hello there", "what time is it", "nao sit down", "turn left", "stop"),
    "near miss": (
        "find the ball",
        "find the white ball",
        "find the black ball",
        "find the red cup",
    ),
}


def _out_of_grammar_row(
    voice: str, speed, kind: str, sentence: str, heard: recognition.Recognition
) -> dict:
    """One row of :func:`out_of_grammar_trials`."""
    return {
        "voice": voice,
        "speed_wpm": int(speed),
        "kind": kind,
        "sentence": sentence,
        "heard": heard.colour,
        "confidence": round(float(heard.confidence), 4),
        "fit": _fit(heard),
        "warp": heard.warp,
        "accepted": bool(heard.accepted),
    }


def _heard_sentences(voice: str, speeds, sentences: dict, rec) -> list[dict]:
    """Every sentence of ``sentences`` spoken by ``voice`` at every speed, heard by ``rec``."""
    rows = []
    for speed in speeds:
        for kind, texts in sentences.items():
            for text in texts:
                rate, samples = synthesis.synthesise(text, voice, int(speed))
                heard = rec.recognise(samples, rate)
                rows.append(_out_of_grammar_row(voice, speed, kind, text, heard))
    return rows


def _out_of_grammar_of(item: tuple) -> list[dict]:
    voice, speed, sentences = item
    return _heard_sentences(voice, (speed,), sentences, recognition.Recogniser())


def _checked_sentences(sentences: dict | None) -> dict:
    """``sentences`` (default :data:`OUT_OF_GRAMMAR`) checked: kind → non-empty sentences."""
    sentences = dict(OUT_OF_GRAMMAR if sentences is None else sentences)
    if not sentences or not all(
        isinstance(t, tuple) and t and all(isinstance(x, str) and x.strip() for x in t)
        for t in sentences.values()
    ):
        raise ValueError("sentences: expected {kind: tuple of non-empty sentences}")
    return sentences


def out_of_grammar_trials(
    voices=VOICES, speeds=SPEEDS, sentences: dict | None = None, *, jobs: int | None = 1
) -> pd.DataFrame:
    """Speak sentences that are not commands and see whether the robot would act on them.

    Returns
    -------
    DataFrame
        One row per (voice, speed, sentence): ``voice``, ``speed_wpm``, ``kind``,
        ``sentence``, ``heard`` (the colour of the phrase kept), ``confidence``, ``fit``,
        ``warp``, ``accepted`` (by the default :class:`~nao_fusion.speech.recognition.Recogniser`:
        a command would be carried out).
    """
    from nao_fusion.data.registry import run_jobs

    sentences = _checked_sentences(sentences)
    voices = checked_names(voices, "voices")
    items = [(v, s, sentences) for v, s in itertools.product(voices, _checked_speeds(speeds))]
    groups = run_jobs(
        _out_of_grammar_of, items, jobs=jobs, progress=False, desc="speech", unit="voice"
    )
    return pd.DataFrame([r for g in groups for r in g])


def _adapted_out_of_grammar_of(item: tuple) -> list[dict]:
    """One voice's sentences outside the grammar, heard on the model adapted to all its
    commands."""
    import tempfile
    from pathlib import Path

    from nao_fusion.speech import adaptation

    voice, commands, speeds, sentences, total = item
    model = adaptation.AcousticModel.load()
    if total is None:  # not accumulated by adapted_trials in this process
        _, stats = _voice_statistics(voice, commands, model)
        total = sum(stats, adaptation.MllrStatistics.zeros(model))
    with tempfile.TemporaryDirectory(prefix="nao-fusion-mllr-") as tmp:
        path = total.transform(model).write(Path(tmp) / "voice.mllr")
        rec = recognition.Recogniser(warps=(1.0,), mllr=path)
        rows = _heard_sentences(voice, speeds, sentences, rec)
        recognition.clear_decoders()  # the transform is removed with its folder
    return rows


def adapted_out_of_grammar_trials(
    trials: pd.DataFrame,
    voices=None,
    speeds=SPEEDS,
    sentences: dict | None = None,
    *,
    jobs: int | None = 1,
) -> pd.DataFrame:
    """:func:`out_of_grammar_trials` heard by the adapted setting :data:`ADAPTED`.

    Each voice's sentences are heard by the N-best posterior (no warps) on the model moved
    by the MLLR transform of **all** that voice's commands in ``trials``, estimated as in
    :func:`adapted_trials` (the phrase :data:`OURS` kept for each command as its
    transcript, no true colour used; none of the sentences is in the adaptation data). The
    confidence and fit thresholds are the recogniser's, chosen unadapted
    (docs/design.md §4.46, §4.56): this measures whether they still keep such sentences
    out. One task per voice, so the table does not depend on ``jobs``. A voice's statistics
    that :func:`adapted_trials` accumulated on the same trials in this process are reused,
    not computed again.

    Parameters
    ----------
    trials : DataFrame
        :func:`recognition_trials` with the setting :data:`OURS`, at least two commands per
        voice.
    voices : sequence of str, optional
        Voices of ``trials`` to speak the sentences (default: every voice of ``trials``).
    speeds : sequence of int
        Speeds (words per minute) of the sentences.
    sentences : dict, optional
        Kind → sentences (default :data:`OUT_OF_GRAMMAR`).

    Returns
    -------
    DataFrame
        The columns of :func:`out_of_grammar_trials`, in its order (voice, speed, sentence).
    """
    from nao_fusion.data.registry import run_jobs

    ours = _adapted_commands(trials)
    known = list(dict.fromkeys(ours["voice"]))
    voices = known if voices is None else list(voices)
    missing = [v for v in voices if v not in known]
    if not voices or missing:
        raise ValueError(
            f"voices: expected voices whose commands are in trials ({known}), got {voices!r}"
        )
    sentences = _checked_sentences(sentences)
    speeds = _checked_speeds(speeds)
    items = []
    for voice in voices:
        commands = _command_tuples(ours[ours["voice"] == voice])
        total = _VOICE_TOTALS.get(_statistics_key(voice, commands))
        items.append((voice, commands, speeds, sentences, total))
    groups = run_jobs(
        _adapted_out_of_grammar_of, items, jobs=jobs, progress=False, desc="speech", unit="voice"
    )
    return pd.DataFrame([r for g in groups for r in g])


def choose_out_of_grammar_fit(fits, max_rejected: float = 0.01) -> float:
    """The out-of-grammar fit threshold: the largest value, rounded down to 0.01, that
    rejects at most ``max_rejected`` of the registered commands whose ``fits`` are given.

    Our criterion (docs/design.md §4.46): it is chosen on the commands of the tuning voices
    alone, so it bounds the commands lost, and the sentences outside the grammar it
    rejects are measured, on those voices and on held-out ones, not optimised.

    Examples
    --------
    >>> choose_out_of_grammar_fit([-0.5, -1.0, -1.234, -3.0], max_rejected=0.25)
    -1.24
    """
    f = np.sort(np.asarray(fits, dtype=float))
    if f.ndim != 1 or f.size == 0 or np.isnan(f).any():
        raise ValueError("fits: expected a non-empty 1-D array of fits without NaN")
    if not 0 <= max_rejected < 1:
        raise ValueError(f"max_rejected: expected a share in [0, 1), got {max_rejected!r}")
    k = int(np.floor(max_rejected * f.size))  # at most k commands fall below the threshold
    return float(np.floor(f[k] * 100) / 100)


def out_of_grammar_rates(trials: pd.DataFrame, by: tuple[str, ...] = ("kind",)) -> pd.DataFrame:
    """Share of out-of-grammar sentences accepted (acted on), per group, with Wilson intervals.

    Returns
    -------
    DataFrame
        ``by`` columns, ``n``, ``accepted``, ``ci_low``, ``ci_high``.
    """
    rows = []
    for keys, group in _groups(trials, by):
        accepted, low, high = _share(group["accepted"])
        rows.append({**keys, "n": len(group), "accepted": accepted, "ci_low": low, "ci_high": high})
    return pd.DataFrame(rows)


def paired_acceptance(
    a: pd.DataFrame,
    b: pd.DataFrame,
    by: tuple[str, ...] = ("grid",),
    *,
    n_boot: int = 2000,
    seed: int = 0,
) -> pd.DataFrame:
    """Sentences outside the grammar acted on by two settings, paired on the same utterances.

    Parameters
    ----------
    a, b : DataFrame
        :func:`out_of_grammar_trials` (or :func:`adapted_out_of_grammar_trials`) of the two
        settings on the same utterances (``voice``, ``speed_wpm``, ``kind``, ``sentence``
        and the ``by`` columns), with ``accepted``.
    by : tuple of str
        Columns to group by, present in both.
    n_boot, seed
        The paired bootstrap of the difference
        (:func:`nao_fusion.evaluation.statistics.paired_difference`, over the group's
        utterances).

    Returns
    -------
    DataFrame
        ``by`` columns, ``n``, ``accepted_a``, ``accepted_b`` (counts), ``only_a`` (accepted
        by ``a`` and not ``b``), ``only_b``, and ``difference`` (share acted on by ``a``
        minus ``b``) with its 95 % interval ``ci_low``, ``ci_high``; per group in the order
        of ``a``.
    """
    from nao_fusion.evaluation.statistics import paired_difference

    keys = list(dict.fromkeys([*by, "voice", "speed_wpm", "kind", "sentence"]))
    for name, t in (("a", a), ("b", b)):
        missing = [c for c in [*keys, "accepted"] if c not in t]
        if missing:
            raise ValueError(f"{name}: expected the columns {missing}")
        if t.duplicated(keys).any():
            raise ValueError(f"{name}: expected one row per utterance of {keys}")
    pair = a[[*keys, "accepted"]].merge(  # a left merge keeps the order of a
        b[[*keys, "accepted"]], on=keys, how="left", suffixes=("_a", "_b"), indicator=True
    )
    if len(a) != len(b) or (pair["_merge"] != "both").any():
        raise ValueError("a, b: expected the same utterances in both")
    rows = []
    for group_keys, group in _groups(pair, by):
        ya, yb = group["accepted_a"].astype(bool), group["accepted_b"].astype(bool)
        diff = paired_difference(ya.to_numpy(float), yb.to_numpy(float), n_boot=n_boot, seed=seed)
        rows.append(
            {
                **group_keys,
                "n": len(group),
                "accepted_a": int(ya.sum()),
                "accepted_b": int(yb.sum()),
                "only_a": int((ya & ~yb).sum()),
                "only_b": int((~ya & yb).sum()),
                "difference": diff.value,
                "ci_low": diff.ci_low,
                "ci_high": diff.ci_high,
            }
        )
    return pd.DataFrame(rows)


def rejected_by_fit(fits: dict, threshold: float) -> pd.DataFrame:
    """Share of registered commands whose fit falls below ``threshold`` (taken as outside
    the grammar, so asked again), per grid, with Wilson intervals.

    Parameters
    ----------
    fits : dict
        Grid name → the fits (nats per frame) of its commands.
    threshold : float
        The out-of-grammar fit.

    Returns
    -------
    DataFrame
        ``grid``, ``commands``, ``rejected_by_fit``, ``ci_low``, ``ci_high``.
    """
    rows = []
    for grid, f in fits.items():
        share, low, high = _share(np.asarray(f, dtype=float) < threshold)
        rows.append(
            {
                "grid": grid,
                "commands": len(f),
                "rejected_by_fit": share,
                "ci_low": low,
                "ci_high": high,
            }
        )
    return pd.DataFrame(rows)


def proportion_interval(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a proportion k/n (scipy.stats.binomtest); (NaN, NaN) if n = 0.

    Wilson rather than the bootstrap here: with 18 trials per colour and most colours at 18
    of 18, a bootstrap interval collapses to [1, 1].
    """
    if n == 0:
        return (np.nan, np.nan)
    from scipy.stats import binomtest

    ci = binomtest(int(k), int(n)).proportion_ci(confidence_level=level, method="wilson")
    return float(ci.low), float(ci.high)


def rates(trials: pd.DataFrame, by: tuple[str, ...] = ("setting", "colour")) -> pd.DataFrame:
    """Recognition, acceptance and accepted-but-wrong rates per group, with Wilson intervals.

    Returns
    -------
    DataFrame
        ``by`` columns, ``n``, ``rate`` (correct top-1), ``ci_low``, ``ci_high``,
        ``accepted`` (share accepted), ``accepted_wrong`` (share accepted and wrong),
        ``accepted_wrong_ci_high``.
    """
    rows = []
    for keys, group in _groups(trials, by):
        n = len(group)
        rate, low, high = _share(group["correct"])
        kw = int(group["accepted_wrong"].sum())
        rows.append(
            {
                **keys,
                "n": n,
                "rate": rate,
                "ci_low": low,
                "ci_high": high,
                "accepted": float(group["accepted"].mean()),
                "accepted_wrong": kw / n,
                "accepted_wrong_ci_high": proportion_interval(kw, n)[1],
            }
        )
    return pd.DataFrame(rows)


def paired_settings(
    trials: pd.DataFrame, a: str, b: str, *, n_boot: int = 2000, seed: int = 0
) -> dict:
    """Recognition rate of setting ``a`` minus that of ``b``, paired on the same utterances.

    An error is seldom alone: the carrier phrases of one colour, voice and speed tend to be
    heard wrong together. The bootstrap therefore resamples whole (voice, speed, colour)
    groups (:func:`nao_fusion.evaluation.statistics.paired_difference` on the groups' shares;
    the groups are of one size, so the mean of the shares is the rate).

    Returns
    -------
    dict
        ``n`` (utterances), ``groups``, ``rate_a``, ``rate_b``, ``difference``, ``ci_low``,
        ``ci_high`` (95 %), ``fixed`` (utterances ``b`` heard wrong and ``a`` right),
        ``broken`` (the reverse).
    """
    from nao_fusion.evaluation.statistics import paired_difference

    keys = ["voice", "speed_wpm", "carrier", "colour"]
    if a == b:
        raise ValueError(f"a, b: expected two different settings, got {a!r} twice")
    for name in (a, b):
        if name not in set(trials["setting"]):
            raise ValueError(f"a, b: expected settings of the trials, got {name!r}")
    pair = trials.pivot_table(index=keys, columns="setting", values="correct", sort=False)
    pair = pair[[a, b]].astype(bool)
    groups = pair.groupby(level=["voice", "speed_wpm", "colour"], sort=False)
    if groups.size().nunique() != 1:
        raise ValueError("trials: expected every (voice, speed, colour) with the same carriers")
    shares = groups.mean()
    diff = paired_difference(shares[a], shares[b], n_boot=n_boot, seed=seed)
    return {
        "n": len(pair),
        "groups": len(shares),
        "rate_a": float(pair[a].mean()),
        "rate_b": float(pair[b].mean()),
        "difference": diff.value,
        "ci_low": diff.ci_low,
        "ci_high": diff.ci_high,
        "fixed": int((pair[a] & ~pair[b]).sum()),
        "broken": int((~pair[a] & pair[b]).sum()),
    }


def goal_verdict(rate: float, ci_low: float, goal: float) -> str:
    """Whether a recognition ``rate`` with its interval's lower end ``ci_low`` meets ``goal``:
    "met" only when the whole interval lies above it (docs/design.md §4.45)."""
    if ci_low >= goal:
        return "met: the whole interval lies above it"
    if rate >= goal:
        return "not established at this n: the rate reaches it, its interval does not"
    return "not met"


def _groups(trials: pd.DataFrame, by: tuple[str, ...]):
    """``({column: value}, rows)`` for each group of ``trials`` by ``by``, in table order."""
    for key, group in trials.groupby(list(by), sort=False):
        yield dict(zip(by, key if isinstance(key, tuple) else (key,), strict=True)), group


def _share(flags) -> tuple[float, float, float]:
    """The share of true ``flags`` and its Wilson interval."""
    k, n = int(np.sum(flags)), len(flags)
    return (k / n, *proportion_interval(k, n))
