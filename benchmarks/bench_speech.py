"""What hearing a command costs, per recogniser setting (docs/design.md §4.33, §4.47).

Every setting of :data:`nao_fusion.studies.speech_commands.SETTINGS` recognises the same
synthesised commands (espeak-ng, the tuning voices); the time per utterance is the median over
a few repeats, after one warm-up (the decoders load their model once per process). Reported
beside PocketSphinx's own grammar search, the peer: the ratio says what the N-best posterior
and the warp search (VTLN, one primed phone-loop pass per warp factor) cost on top of it. The
real-time factor is the time over the utterance's duration (below 1: faster than speech).
Synthesis is done before the clock, and the recogniser's memory of its passes is emptied
before each utterance, so that each setting is timed as a robot running it alone would be.
"""

from __future__ import annotations

import itertools
import time

import numpy as np
import pandas as pd

from nao_fusion.speech import recognition, synthesis
from nao_fusion.studies import speech_commands


def main(quick: bool = False) -> pd.DataFrame:
    if not synthesis.espeak_available():
        raise RuntimeError("bench_speech needs espeak-ng (make system-deps)")
    voices = speech_commands.VOICES[:1] if quick else speech_commands.VOICES
    texts = ("find the purple ball", "nao please find the red ball")
    utterances = [
        synthesis.synthesise(text, voice, 175) for voice, text in itertools.product(voices, texts)
    ]
    seconds = sum(samples.size / rate for rate, samples in utterances)
    repeats = 1 if quick else 3
    rows = []
    for name, kwargs in speech_commands.SETTINGS.items():
        rec = recognition.Recogniser(**kwargs)
        rec.recognise(utterances[0][1], utterances[0][0])  # warm-up: load the decoders
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            for rate, samples in utterances:
                recognition._forget()  # time the decoding, not the memory of earlier passes
                rec.recognise(samples, rate)
            times.append(time.perf_counter() - t0)
        total = float(np.median(times))
        rows.append(
            {
                "setting": name,
                "utterances": len(utterances),
                "ms_per_utterance": 1000 * total / len(utterances),
                "real_time_factor": total / seconds,
            }
        )
    table = pd.DataFrame(rows)
    peer = table.loc[table["setting"] == "grammar search + noise floor", "ms_per_utterance"]
    table["ratio_to_grammar_search"] = table["ms_per_utterance"] / float(peer.iloc[0])
    return table
