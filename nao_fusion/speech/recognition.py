"""Spoken-command recognition with PocketSphinx over a grammar of registered commands.

Thesis §2.1.2 and Appendix B.1 (title only): NAO hears "NAO, please find the purple ball!"
through ALSpeechRecognition, whose vocabulary is registered beforehand, and keeps the
command recognised with the highest confidence. ALSpeechRecognition is NAO's own (closed)
engine; thesis: its settings are not available. Our choice (docs/design.md §4.33):
**PocketSphinx** (the ``pocketsphinx`` wheel from PyPI, which ships a US-English acoustic
model and the CMU pronouncing dictionary), with the registered commands written as a JSGF
grammar (:func:`jsgf_grammar`), because it is the open, offline recogniser that takes a
grammar of commands as ALSpeechRecognition does.

Two ways of deciding, both measured in notebook 08:

``"grammar"`` (the naive setting)
    PocketSphinx's finite-state-grammar search over the JSGF grammar; the hypothesis is its
    best path, the confidence PocketSphinx's lattice posterior of that path. On
    espeak-ng's synthetic speech this hears "purple" as "blue" and often reaches no final
    state at all (no hypothesis), because espeak-ng's pauses are *digital* silence (exact
    zeros), whose log-spectrum the acoustic model has never seen.

``"rescored"`` (the default)
    Every registered phrase is aligned to the whole utterance (PocketSphinx's forced
    alignment, wide beams, so no phrase is pruned away), its acoustic score turned into a
    posterior over the registered phrases with the acoustic scale 1/20 (the ``ascale``
    PocketSphinx uses for its own posteriors), and the posteriors of the phrases of one
    colour summed: the command of highest confidence is kept. Before decoding, a seeded
    noise floor at −60 dBFS (a quiet room's microphone) replaces digital silence.

Below :data:`CONFIDENCE_THRESHOLD` the command is *not accepted*: the robot asks again
rather than guess (:attr:`Recognition.accepted`).

The confidence is a posterior over the registered phrases only: "hello there" gets some
phrase, at a confidence near 1. So ``"rescored"`` also measures how well the best phrase
fits the audio at all — its log-likelihood against a free phone loop's (PocketSphinx's
allphone search, every phone sequence allowed), per 10 ms frame (:attr:`Recognition.fit`):
near 0 when the phrase is what was said, far below 0 when the utterance is something else.
Below :data:`OUT_OF_GRAMMAR_FIT` the utterance is taken as out of the grammar and not
accepted either (docs/design.md §4.46).

Voices differ in vocal-tract length, which moves every formant by about the same factor; the
acoustic model was trained on other voices. ``"rescored"`` therefore normalises the voice
first (**vocal-tract length normalisation**, VTLN; Lee & Rose, "A frequency warping approach
to speaker normalization", IEEE Trans. Speech Audio Process. 6(1), 1998): PocketSphinx's
front end can warp the frequency axis of its filter bank by a factor α (``warp_type =
inverse_linear``), and the factor kept for an utterance is the one of :data:`WARPS` under
which the free phone loop scores the audio best — maximum likelihood over the warps, with a
model that knows nothing of the commands, so the choice of warp cannot favour one phrase.
The phrases are then aligned under that warp only. Thesis: not available (ALSpeechRecognition's
front end is closed); our choice (docs/design.md §4.47).

Pronunciations: CMUdict has no "NAO"; it is registered as N AW ("now", as Aldebaran says it).
"""

from __future__ import annotations

import collections
import functools
import hashlib
import itertools
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from nao_fusion.core import colours
from nao_fusion.core.scalars import is_real_number
from nao_fusion.speech import audio

__all__ = [
    "CARRIERS",
    "CONFIDENCE_THRESHOLD",
    "METHODS",
    "OUT_OF_GRAMMAR_FIT",
    "Command",
    "Recogniser",
    "Recognition",
    "clear_decoders",
    "jsgf_grammar",
    "registered_commands",
]

#: The carrier phrases of a command, ``{colour}`` standing for the colour word. Thesis
#: §2.1.2 quotes "NAO, please find the purple ball!"; the vocabulary itself is not
#: available. Our choice: that sentence, with "NAO" and "please" optional.
CARRIERS: tuple[str, ...] = (
    "find the {colour} ball",
    "nao find the {colour} ball",
    "nao please find the {colour} ball",
)

#: Words missing from CMUdict, with their ARPABET pronunciation.
EXTRA_PRONUNCIATIONS: dict[str, str] = {"nao": "N AW"}

#: Confidence below which a command is not accepted (the robot asks again). Our choice.
CONFIDENCE_THRESHOLD = 0.8

#: Fit (nats per frame, :attr:`Recognition.fit`) below which an utterance is taken as out of
#: the grammar and not accepted. Chosen on the tuning voices
#: (:func:`nao_fusion.studies.speech_commands.choose_out_of_grammar_fit`: at most 1 % of their
#: registered commands rejected, rounded down to 0.01); notebook 08 checks it.
OUT_OF_GRAMMAR_FIT = -1.66

#: Frequency-warp factors α searched per utterance (VTLN, see the module docstring): Lee &
#: Rose's range 0.88–1.12, in steps of 0.04 rather than their 0.02 (each factor costs one more
#: phone-loop pass). 1.0 is no warp. Our choice, from the literature, not tuned on our voices.
WARPS: tuple[float, ...] = (0.88, 0.92, 0.96, 1.0, 1.04, 1.08, 1.12)

#: Sample rate of the acoustic model (Hz).
MODEL_RATE_HZ = 16000

#: Decision methods, see the module docstring.
METHODS = ("grammar", "rescored")

#: Acoustic scale of the posteriors: PocketSphinx's default ``ascale`` (20).
ACOUSTIC_SCALE = 20.0

#: PocketSphinx hypothesis scores are log-base-1.0001 values shifted right by 10 bits.
_NATS_PER_SCORE_UNIT = 1024 * np.log(1.0001)

#: Paths read from the word lattice's N-best list.
N_BEST = 200

#: Beams wide enough that no registered phrase is pruned during its alignment.
_WIDE_BEAMS = {"beam": 1e-80, "pbeam": 1e-80, "wbeam": 1e-60}


@dataclass(frozen=True)
class Command:
    """One registered command: the colour asked for and the phrases that say it."""

    colour: str
    phrases: tuple[str, ...]

    def __post_init__(self) -> None:
        colours.colour_index(self.colour)
        if not self.phrases or not all(isinstance(p, str) and p.strip() for p in self.phrases):
            raise ValueError(f"phrases: expected non-empty strings, got {self.phrases!r}")


def registered_commands(
    terms: tuple[str, ...] = colours.COLOURS, carriers: tuple[str, ...] = CARRIERS
) -> tuple[Command, ...]:
    """One :class:`Command` per colour term, each with every carrier phrase.

    Examples
    --------
    >>> registered_commands(("purple",), ("find the {colour} ball",))[0].phrases
    ('find the purple ball',)
    """
    if not carriers or not all("{colour}" in c for c in carriers):
        raise ValueError(f"carriers: expected phrases containing '{{colour}}', got {carriers!r}")
    return tuple(Command(term, tuple(c.format(colour=term) for c in carriers)) for term in terms)


def jsgf_grammar(commands: tuple[Command, ...]) -> str:
    """The JSGF grammar whose sentences are exactly the registered phrases.

    One public rule ``<command>``, an alternative per phrase (JSGF V1.0).

    Examples
    --------
    >>> print(jsgf_grammar(registered_commands(("red",), ("find the {colour} ball",))))
    #JSGF V1.0;
    grammar nao_commands;
    public <command> = find the red ball;
    """
    phrases = [p for c in commands for p in c.phrases]
    if not phrases:
        raise ValueError("commands: expected at least one registered command")
    return "#JSGF V1.0;\ngrammar nao_commands;\npublic <command> = " + " | ".join(phrases) + ";"


@dataclass(frozen=True)
class Recognition:
    """What the recogniser heard.

    Attributes
    ----------
    text : str or None
        The registered phrase kept (highest confidence); None when nothing was recognised.
    colour : str or None
        Its colour.
    confidence : float
        In [0, 1]: the posterior of ``colour`` (``"rescored"``) or PocketSphinx's path
        posterior (``"grammar"``); 0 when nothing was recognised.
    accepted : bool
        ``confidence ≥ threshold`` and, for ``"rescored"``, ``fit ≥`` the recogniser's
        out-of-grammar fit: the robot acts; otherwise it asks again.
    method : str
    posteriors : dict
        Colour → posterior (``"rescored"`` only; empty for ``"grammar"``).
    fit : float or None
        ``"rescored"`` only: the kept phrase's log-likelihood minus a free phone loop's, per
        10 ms frame (nats; −inf when no phrase could be aligned); None for ``"grammar"``.
    warp : float or None
        ``"rescored"`` only: the frequency-warp factor the utterance was decoded under
        (1.0 without VTLN); None for ``"grammar"``.
    """

    text: str | None
    colour: str | None
    confidence: float
    accepted: bool
    method: str
    posteriors: dict = field(default_factory=dict)
    fit: float | None = None
    warp: float | None = None

    def as_dict(self) -> dict:
        """``{"text", "colour", "confidence", "accepted", "fit", "warp"}`` for an episode's
        JSON record (``fit`` None where not measured or −inf, ``warp`` None where none)."""
        fit = None if self.fit is None or not np.isfinite(self.fit) else round(self.fit, 4)
        return {
            "text": self.text,
            "colour": self.colour,
            "confidence": round(float(self.confidence), 4),
            "accepted": bool(self.accepted),
            "fit": fit,
            "warp": self.warp,
        }


#: Name of the free phone-loop search of every decoder (:func:`_phone_loop_score`).
_PHONE_LOOP = "phone_loop"


@functools.cache
def _decoder(
    wide: bool,
    warp: float = 1.0,
    mllr: tuple[str, str] | None = None,
    model: tuple[str, str] | None = None,
):
    """One PocketSphinx decoder per process, beam setting, frequency-warp factor, MLLR
    transform and acoustic model (each ``(path, digest of its content)``, so that a rewritten
    file gets a new decoder; loading the model takes ~0.3 s). ``model`` None: the wheel's."""
    import pocketsphinx

    kwargs = {"lm": None, "loglevel": "FATAL", "bestpath": True}
    if model is not None:
        kwargs["hmm"] = model[0]
    if wide:
        kwargs.update(_WIDE_BEAMS)
    if warp != 1.0:
        kwargs.update(warp_type="inverse_linear", warp_params=repr(float(warp)))
    if mllr is not None:
        kwargs["mllr"] = mllr[0]
    decoder = pocketsphinx.Decoder(**kwargs)
    for word, phones in EXTRA_PRONUNCIATIONS.items():
        decoder.add_word(word, phones)
    decoder.add_allphone_file(_PHONE_LOOP, None)  # the free phone loop of _phone_loop_score
    return decoder


def clear_decoders() -> None:
    """Drop every decoder this process keeps (each holds a model in memory): after a
    recognition with an MLLR transform that will not be used again."""
    _decoder.cache_clear()


#: The grammar of the first, priming pass of :func:`_decode` (one word: a cheap search; the
#: estimate it leaves does not depend on the search).
_PRIMING_GRAMMAR = "#JSGF V1.0;\ngrammar priming;\npublic <priming> = ball;"


def _decode(decoder, pcm: bytes, grammar: str) -> None:
    """Decode the whole utterance ``pcm`` (16 kHz int16 bytes) with the grammar search of
    ``grammar`` so that the result depends on the utterance alone.

    PocketSphinx carries its cepstral-mean estimate from one utterance to the next: the
    same audio decoded after another utterance scores differently (seen with the 5.1
    wheel whatever ``cmn`` says), so a command's recognition would depend on what was heard
    before it and on the order of a batch. The first pass starts from a reset front end
    (:func:`_prime`), so the estimate after it is a function of that utterance only; the
    second pass, the one kept, is therefore a pure function of the audio — the utterance's
    own cepstral mean, as batch CMN intends (docs/design.md §4.45). The first pass runs a
    one-word grammar: the estimate is the acoustic front end's, whatever the search (the
    kept pass is the same, byte for byte, as after a first pass with the full grammar), and
    the small search costs less.
    """
    _prime(decoder, pcm)
    _search(decoder, grammar)
    decoder.start_utt()
    decoder.process_raw(pcm, full_utt=True)
    decoder.end_utt()


def _prime(decoder, pcm: bytes) -> None:
    """The first, priming pass of :func:`_decode`: a one-word search over ``pcm``, after which
    the decoder's cepstral-mean estimate is that of ``pcm`` alone.

    The front end is first reset to its state in a new decoder (``reinit_feat``, 0.2 ms): one
    pass does not always wash out what the utterance before left in it (seen: a phone loop's
    score 0.1 nats off after another utterance), so without the reset a result could depend
    on the utterances a process had heard before (docs/design.md §4.45).
    """
    decoder.reinit_feat()
    if decoder.get_fsg("priming") is None:
        decoder.add_jsgf_string("priming", _PRIMING_GRAMMAR)
    decoder.activate_search("priming")
    decoder.start_utt()
    decoder.process_raw(pcm, full_utt=True)
    decoder.end_utt()


def _phone_loop_score(decoder, pcm: bytes) -> float:
    """Log-likelihood (nats) of the best phone sequence of ``pcm``: PocketSphinx's allphone
    search without a phone language model (every phone may follow every phone).

    Run right after a pass over the same ``pcm`` (:func:`_decode` or :func:`_prime`), so that
    the cepstral-mean estimate is that utterance's own and the score a function of the audio
    alone.
    """
    decoder.activate_search(_PHONE_LOOP)  # added by _decoder
    decoder.start_utt()
    decoder.process_raw(pcm, full_utt=True)
    decoder.end_utt()
    hyp = decoder.hyp()
    if hyp is None or hyp.score <= 0:
        return -np.inf
    return decoder.get_logmath().log(hyp.score) * _NATS_PER_SCORE_UNIT


#: The results of the last decoding passes, by (pass, warp factor, MLLR transform and model,
#: [grammar,] audio digest). Every pass is a function of its audio alone (:func:`_decode`), so settings
#: that share one (the unwarped N-best posterior and the warp search at α = 1 decode the same
#: utterance alike) compute it once per process. A few entries: the settings of one
#: utterance run one after the other.
_PASSES: collections.OrderedDict = collections.OrderedDict()
_PASSES_KEPT = 32


def _remembered(key: tuple, compute):
    """``compute()``, or its value from :data:`_PASSES` if ``key`` was computed lately."""
    if key in _PASSES:
        _PASSES.move_to_end(key)
        return _PASSES[key]
    value = compute()
    _PASSES[key] = value
    if len(_PASSES) > _PASSES_KEPT:
        _PASSES.popitem(last=False)
    return value


def _forget() -> None:
    """Empty :data:`_PASSES` (for tests of the decoder itself)."""
    _PASSES.clear()


def _primed_loop_score(decoder, pcm: bytes) -> float:
    """:func:`_phone_loop_score` after a priming pass (:func:`_prime`) of the same audio."""
    _prime(decoder, pcm)
    return _phone_loop_score(decoder, pcm)


def _search(decoder, grammar: str) -> None:
    """Activate the grammar search of ``grammar`` in ``decoder`` (added once per decoder)."""
    name = "commands_" + hashlib.sha256(grammar.encode()).hexdigest()[:12]
    if decoder.get_fsg(name) is None:
        decoder.add_jsgf_string(name, grammar)
    decoder.activate_search(name)


class Recogniser:
    """Recognise one of the registered commands in an utterance.

    Parameters
    ----------
    commands : tuple of Command, optional
        Default :func:`registered_commands` (9 colours × :data:`CARRIERS`).
    method : {"rescored", "grammar"}
        See the module docstring.
    threshold : float
        Confidence below which the command is not accepted.
    noise_dbfs : float or None
        RMS of the noise floor added before decoding (dB re full scale); None adds none.
        Default −60 for ``"rescored"``, None for ``"grammar"`` (the naive setting).
    seed : int
        Seed of the noise floor: the same utterance and seed give the same result.
    out_of_grammar_fit : float or None
        ``"rescored"`` only: fit (nats per frame, :attr:`Recognition.fit`) below which the
        utterance is taken as out of the grammar and not accepted; None accepts whatever the
        fit (the confidence alone decides).
    warps : tuple of float
        ``"rescored"`` only: the frequency-warp factors searched per utterance (VTLN, see the
        module docstring), each in [0.5, 2]; ``(1.0,)`` decodes unwarped (no VTLN). Default
        :data:`WARPS`.
    mllr : path or None
        ``"rescored"`` only: a speaker's MLLR transform of the acoustic model
        (:mod:`nao_fusion.speech.adaptation`) that every pass decodes with; None (the
        default) decodes with the model as shipped. Notebook 08 adapts to each voice with
        its other commands (docs/design.md §4.56).
    model : path or None
        ``"rescored"`` only: the directory of an acoustic model in the wheel's format to
        decode with instead of the wheel's, such as a copy with moved means
        (:func:`nao_fusion.speech.adaptation.write_model`); None (the default): the wheel's.
    """

    def __init__(
        self,
        commands: tuple[Command, ...] | None = None,
        *,
        method: str = "rescored",
        threshold: float = CONFIDENCE_THRESHOLD,
        noise_dbfs: float | str | None = "default",
        seed: int = 0,
        out_of_grammar_fit: float | None = OUT_OF_GRAMMAR_FIT,
        warps: tuple[float, ...] = WARPS,
        mllr: str | os.PathLike | None = None,
        model: str | os.PathLike | None = None,
    ) -> None:
        if method not in METHODS:
            raise ValueError(f"method: expected one of {METHODS}, got {method!r}")
        if not 0 <= threshold <= 1:
            raise ValueError(f"threshold: expected a confidence in [0, 1], got {threshold!r}")
        if out_of_grammar_fit is not None and not (
            is_real_number(out_of_grammar_fit) and out_of_grammar_fit <= 0
        ):
            raise ValueError(
                "out_of_grammar_fit: expected None or a fit ≤ 0 (nats per frame), got "
                f"{out_of_grammar_fit!r}"
            )
        self.out_of_grammar_fit = out_of_grammar_fit
        try:
            warps = tuple(float(w) for w in warps)
        except (TypeError, ValueError):
            raise TypeError(f"warps: expected a tuple of warp factors, got {warps!r}") from None
        if not warps or not all(0.5 <= w <= 2.0 for w in warps) or len(set(warps)) < len(warps):
            raise ValueError(
                f"warps: expected distinct warp factors in [0.5, 2] (1.0: no warp), got {warps!r}"
            )
        self.warps = warps
        mllr_key = model_key = None
        if mllr is not None:
            if method != "rescored":
                raise ValueError(f"mllr: only the 'rescored' method adapts, got {method!r}")
            from nao_fusion.speech import adaptation

            path = Path(mllr)
            try:
                content = path.read_bytes()
                adaptation.MllrTransform.parse(content.decode())
            except (OSError, UnicodeDecodeError, ValueError) as error:
                raise ValueError(
                    f"mllr: expected an MLLR transform file, got {str(mllr)!r} ({error})"
                ) from None
            mllr_key = (str(path.resolve()), hashlib.sha256(content).hexdigest())
        if model is not None:
            if method != "rescored":
                raise ValueError(f"model: only the 'rescored' method takes a model, got {method!r}")
            from nao_fusion.speech import adaptation

            model_key = adaptation.model_digest(model)
        # what every pass depends on besides the warp and the audio: (MLLR, model), each
        # (path, digest of its content) or None
        self._adaptation = (mllr_key, model_key)
        self.commands = registered_commands() if commands is None else tuple(commands)
        if not self.commands or not all(isinstance(c, Command) for c in self.commands):
            raise TypeError("commands: expected a non-empty tuple of Command")
        self.method = method
        self.threshold = float(threshold)
        if noise_dbfs == "default":
            noise_dbfs = -60.0 if method == "rescored" else None
        self.noise_dbfs = noise_dbfs
        self.seed = int(seed)
        self.grammar = jsgf_grammar(self.commands)
        self._phrases = [(c.colour, p) for c in self.commands for p in c.phrases]

    def recognise_wav(self, path) -> Recognition:
        """:meth:`recognise` the command in a WAV file (any sample rate ≥ 8 kHz)."""
        rate, samples = audio.read_wav(path)
        return self.recognise(samples, rate)

    def recognise(self, samples, rate: int) -> Recognition:
        """Recognise the command spoken in mono float ``samples`` at ``rate`` Hz: the audio
        the decoder hears (:meth:`decoder_audio`), decoded."""
        pcm = self.decoder_audio(samples, rate)
        if self.method == "grammar":
            return self._grammar(pcm)
        return self._rescored(pcm)

    def decoder_audio(self, samples, rate: int) -> bytes:
        """What the decoder hears of mono float ``samples`` at ``rate`` Hz: resampled to
        16 kHz (:func:`nao_fusion.speech.audio.resample_to`), given 0.2 s of leading and
        trailing pause and the noise floor, as int16 bytes."""
        x = np.asarray(samples, dtype=np.float64)
        if x.ndim != 1 or x.size < audio.MIN_DURATION_S * rate:
            raise audio.WavError(
                f"samples: expected a mono utterance of at least {audio.MIN_DURATION_S} s, "
                f"got shape {x.shape} at {rate} Hz"
            )
        peak = float(np.abs(x).max())  # NaN or infinity: refused by audio.resample_to below
        if np.isfinite(peak) and peak > 1.0:  # the package's floats lie in [−1, 1] (speech.audio)
            hint = " (16-bit values? divide by 32768)" if peak > 2.0 else ""
            raise audio.WavError(
                f"samples: expected float samples in [-1, 1], got a peak of {peak:g}{hint}"
            )
        y = audio.resample_to(x, rate, MODEL_RATE_HZ)
        pad = np.zeros(int(0.2 * MODEL_RATE_HZ))
        y = np.concatenate([pad, y, pad])
        if self.noise_dbfs is not None:
            y = y + audio.noise_floor(y.size, self.noise_dbfs, self.seed)
        return audio.to_int16(y).tobytes()

    def _grammar(self, pcm: bytes) -> Recognition:
        decoder = _decoder(False)
        _decode(decoder, pcm, self.grammar)
        hyp = decoder.hyp()
        if hyp is None or not hyp.hypstr:
            return Recognition(None, None, 0.0, False, "grammar")
        colour = next((c for c, p in self._phrases if p == hyp.hypstr), None)
        confidence = float(hyp.prob)
        accepted = colour is not None and confidence >= self.threshold
        return Recognition(hyp.hypstr, colour, confidence, accepted, "grammar")

    def phrase_scores(self, pcm: bytes) -> np.ndarray:
        """Log-likelihood (nats) of every registered phrase on the utterance; −inf if absent.

        One pass of PocketSphinx's grammar search with wide beams (no phrase pruned early),
        then its N-best list from the word lattice (up to :data:`N_BEST` paths): a phrase's
        score is that of its best path. A phrase on no listed path scores −inf.
        """
        return self._aligned(pcm, phone_loop=False)[0]

    def _aligned(
        self, pcm: bytes, *, phone_loop: bool, warp: float = 1.0
    ) -> tuple[np.ndarray, float, int]:
        """:meth:`phrase_scores` under the frequency warp ``warp``, then (``phone_loop``) the
        free phone loop's log-likelihood (nats; :func:`_phone_loop_score`; NaN otherwise)
        and the utterance's frames."""
        decoder = _decoder(True, warp, *self._adaptation)
        digest = hashlib.sha256(pcm).digest()
        key = ("aligned", warp, self._adaptation, self.grammar, digest)
        decoded_now = key not in _PASSES
        scores, frames = _remembered(key, lambda: self._nbest_scores(decoder, pcm))
        if not phone_loop:
            return scores.copy(), np.nan, frames
        # right after this decode the decoder needs no priming pass
        score_loop = _phone_loop_score if decoded_now else _primed_loop_score
        key = ("loop", warp, self._adaptation, digest)
        loop = _remembered(key, lambda: score_loop(decoder, pcm))
        return scores.copy(), loop, frames

    def _nbest_scores(self, decoder, pcm: bytes) -> tuple[np.ndarray, int]:
        """Decode ``pcm`` (:func:`_decode`) and read every phrase's best N-best path score
        (:meth:`phrase_scores`), with the utterance's frames."""
        _decode(decoder, pcm, self.grammar)
        logmath = decoder.get_logmath()
        index = {p: i for i, (_, p) in enumerate(self._phrases)}
        scores = np.full(len(self._phrases), -np.inf)
        if decoder.hyp() is not None:
            for hyp in itertools.islice(decoder.nbest(), N_BEST):
                if hyp is None:  # the N-best iterator yields None for a path it cannot read
                    continue
                i = index.get(hyp.hypstr)
                if i is not None and hyp.score > 0:
                    scores[i] = max(scores[i], logmath.log(hyp.score) * _NATS_PER_SCORE_UNIT)
        return scores, int(decoder.n_frames())

    @property
    def phrases(self) -> tuple[tuple[str, str], ...]:
        """Every registered phrase with its colour, ``(colour, phrase)``, in the order of
        :meth:`phrase_scores` and :meth:`warp_scores`."""
        return tuple(self._phrases)

    def phrase_phones(self) -> np.ndarray:
        """Number of phones of every phrase of :attr:`phrases` in the decoder's dictionary
        (CMUdict and :data:`EXTRA_PRONUNCIATIONS`), shape (n_phrases,)."""
        decoder = _decoder(True)
        return np.array(
            [sum(len(decoder.lookup_word(w).split()) for w in p.split()) for _, p in self._phrases]
        )

    def warp_scores(self, pcm: bytes) -> tuple[np.ndarray, np.ndarray, int]:
        """Every phrase's score and the free phone loop's under every factor of :attr:`warps`.

        What :meth:`recognise` computes under the chosen warp only, for every warp: for the
        comparison of ways of using the warps (``tools/speech_levers.py``). Costs one
        N-best decode and one phone-loop pass per warp.

        Parameters
        ----------
        pcm : bytes
            16 kHz int16 audio (:meth:`decoder_audio`).

        Returns
        -------
        (scores, loops, frames)
            ``scores`` (n_warps, n_phrases): log-likelihood (nats) of every phrase of
            :attr:`phrases` (:meth:`phrase_scores`), −inf where absent; ``loops`` (n_warps,):
            the phone loop's log-likelihood (nats); ``frames``: the utterance's 10 ms frames.
        """
        rows = [self._aligned(pcm, phone_loop=True, warp=w) for w in self.warps]
        scores = np.stack([r[0] for r in rows])
        loops = np.array([r[1] for r in rows])
        return scores, loops, rows[0][2]

    def best_warp(self, pcm: bytes) -> float:
        """The factor of :attr:`warps` under which the free phone loop scores ``pcm`` (16 kHz
        int16 bytes) best (VTLN by maximum likelihood; ties go to the first listed).

        Each warp has its own decoder, primed on ``pcm`` (:func:`_prime`), so every score is
        a function of the audio alone."""
        if len(self.warps) == 1:
            return self.warps[0]
        digest = hashlib.sha256(pcm).digest()
        loops = [
            _remembered(
                ("loop", warp, self._adaptation, digest),
                lambda w=warp: _primed_loop_score(_decoder(True, w, *self._adaptation), pcm),
            )
            for warp in self.warps
        ]
        return self.warps[int(np.argmax(loops))]

    def decide(self, log_weights) -> tuple[str, int, dict]:
        """The command kept from the unnormalised log-posteriors ``log_weights`` of the phrases
        of :attr:`phrases` (shape (n_phrases,); −inf for a phrase ruled out; at least one
        finite): the phrases' posteriors summed per colour, the colour of highest posterior
        kept (ties go to the first registered) and, of its phrases, the most probable.

        Returns
        -------
        (colour, kept, posteriors)
            The colour, the index of the kept phrase in :attr:`phrases`, and colour → posterior.
        """
        z = np.asarray(log_weights, dtype=np.float64)
        if z.shape != (len(self._phrases),) or not np.isfinite(z).any():
            raise ValueError(
                f"log_weights: expected shape ({len(self._phrases)},) with a finite entry, "
                f"got shape {z.shape}"
            )
        p = np.exp(z - z[np.isfinite(z)].max())
        p = np.where(np.isfinite(z), p, 0.0)
        p /= p.sum()
        terms = [c.colour for c in self.commands]
        by_colour = {t: 0.0 for t in terms}
        for (colour, _), pi in zip(self._phrases, p, strict=True):
            by_colour[colour] += float(pi)
        colour = max(terms, key=lambda t: (by_colour[t], -terms.index(t)))
        best = [i for i, (c, _) in enumerate(self._phrases) if c == colour]
        return colour, max(best, key=lambda i: p[i]), by_colour

    def _rescored(self, pcm: bytes) -> Recognition:
        warp = self.best_warp(pcm)
        # the chosen warp's phone loop is remembered from the search
        scores, loop, frames = self._aligned(pcm, phone_loop=True, warp=warp)
        terms = [c.colour for c in self.commands]
        if not np.isfinite(scores).any():
            return Recognition(
                None, None, 0.0, False, "rescored", dict.fromkeys(terms, 0.0), -np.inf, warp
            )
        colour, kept, by_colour = self.decide(scores / ACOUSTIC_SCALE)
        confidence = by_colour[colour]
        fit = float((scores[kept] - loop) / max(frames, 1)) if np.isfinite(loop) else -np.inf
        accepted = confidence >= self.threshold and (
            self.out_of_grammar_fit is None or fit >= self.out_of_grammar_fit
        )
        return Recognition(
            self._phrases[kept][1], colour, confidence, accepted, "rescored", by_colour, fit, warp
        )
