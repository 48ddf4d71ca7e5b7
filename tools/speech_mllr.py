"""Speaker adaptation (a global MLLR transform per voice) against the recogniser, off the held-out
voices.

The lever left by docs/design.md §4.48, measured here (§4.56). For every voice of a grid:

1. every command is recognised by the recogniser (``Recogniser()``, ours), and its kept
   phrase is taken as the utterance's transcript: **unsupervised**, no true label is used;
2. each utterance is force-aligned to that transcript and its MLLR statistics accumulated
   (:mod:`nao_fusion.speech.adaptation`), once unwarped and once under the warp the
   recogniser chose for it;
3. each utterance is then recognised again with the transform estimated on **the voice's
   other utterances** (leave one out: the statistics summed minus its own), as a robot
   that has heard this user's other commands would hear the next one:
   * "MLLR": the N-best posterior without warps, on the adapted model;
   * "MLLR under the chosen warp": the same under the warp the recogniser chose, the
     transform estimated on features of each utterance's chosen warp.

Prints, per grid, the table of ``tools/speech_levers.py`` (commands right, accepted, accepted
wrong, the paired difference from the recogniser with whole (voice, speed, colour) groups
resampled) for the recogniser, the unwarped N-best posterior and the two adapted settings.
The rule of §4.48 decides: adopt only with an interval above 0 on the development grid and no
fewer tuning commands right.

Usage: ``.venv/bin/python tools/speech_mllr.py [tuning|development|second-development] [--jobs N]
[--save CSV]`` (a grid of 324 commands: about 10 min at 2 jobs).
"""

from __future__ import annotations

import argparse
import itertools
import tempfile
from pathlib import Path

import pandas as pd
from speech_levers import GRIDS, lever_table

from nao_fusion.core import colours
from nao_fusion.data.registry import run_jobs
from nao_fusion.evaluation.tables import markdown_table
from nao_fusion.speech import adaptation, recognition, synthesis

OURS = "warp of best phone loop (ours)"
SETTINGS = (OURS, "no warp", "MLLR", "MLLR under the chosen warp")

#: A second development grid, declared (and committed) before it was first decoded, because
#: the first one left the question open (docs/design.md §4.56): every base voice of espeak-ng's
#: English that no held-out voice uses, each with a male and a female variant that no grid
#: uses, at one speed that no grid uses. Decided on it alone, by the rule of §4.48, for the
#: "MLLR" setting.
SECOND_DEVELOPMENT_VOICES = tuple(
    f"{base}+{variant}"
    for base in ("en-us", "en-gb", "en-gb-scotland", "en-gb-x-rp", "en-gb-x-gbclan", "en-029")
    for variant in ("m3", "f5")
)
GRIDS = {**GRIDS, "second-development": (SECOND_DEVELOPMENT_VOICES, (165,))}


def _voice_trials(item: tuple) -> list[dict]:
    """Every command of one voice (all speeds of the grid), recognised with and without the
    voice's leave-one-out transforms."""
    voice, speeds = item
    model = adaptation.AcousticModel.load()
    ours, flat = recognition.Recogniser(), recognition.Recogniser(warps=(1.0,))
    commands = []
    for speed, carrier, term in itertools.product(speeds, recognition.CARRIERS, colours.COLOURS):
        rate, samples = synthesis.synthesise(carrier.format(colour=term), voice, speed)
        pcm = ours.decoder_audio(samples, rate)
        first = ours.recognise(samples, rate)
        stats = {}
        for key, warp in (("MLLR", 1.0), ("MLLR under the chosen warp", first.warp)):
            stats[key] = adaptation.MllrStatistics.zeros(model)  # no transcript: no data
            if first.text is not None:
                aligned = adaptation.align(pcm, first.text, warp=warp)
                stats[key] = adaptation.MllrStatistics.of_alignment(aligned, model)
        commands.append(
            {
                "voice": voice,
                "speed_wpm": int(speed),
                "carrier": carrier.replace("{colour}", "…"),
                "colour": term,
                "samples": (samples, rate),
                "decided": {OURS: first, "no warp": flat.recognise(samples, rate)},
                "stats": stats,
                "warp": first.warp,
            }
        )
    totals = {
        key: sum((c["stats"][key] for c in commands), adaptation.MllrStatistics.zeros(model))
        for key in commands[0]["stats"]
    }
    rows = []
    with tempfile.TemporaryDirectory(prefix="nao-fusion-mllr-") as tmp:
        for i, command in enumerate(commands):
            for key, total in totals.items():
                path = Path(tmp) / f"{i}-{len(rows)}.mllr"
                (total - command["stats"][key]).transform(model).write(path)
                warps = (1.0,) if key == "MLLR" else (command["warp"],)
                adapted = recognition.Recogniser(warps=warps, mllr=path)
                command["decided"][key] = adapted.recognise(*command["samples"])
                recognition.clear_decoders()  # one transform per utterance: no reuse
            for name in SETTINGS:
                heard = command["decided"][name]
                rows.append(
                    {
                        "setting": name,
                        **{k: command[k] for k in ("voice", "speed_wpm", "carrier", "colour")},
                        "heard": heard.colour,
                        "confidence": heard.confidence,
                        "correct": heard.colour == command["colour"],
                        "accepted": bool(heard.accepted),
                    }
                )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("grid", nargs="?", default="tuning", choices=sorted(GRIDS))
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--save", type=Path, help="also write every decision (CSV)")
    args = parser.parse_args()
    voices, speeds = GRIDS[args.grid]
    items = [(voice, tuple(int(s) for s in speeds)) for voice in voices]
    groups = run_jobs(
        _voice_trials, items, jobs=args.jobs, progress=True, desc=f"{args.grid}", unit="voice"
    )
    trials = pd.DataFrame([r for g in groups for r in g])
    if args.save:
        trials.to_csv(args.save, index=False)
    table = lever_table(trials, list(SETTINGS))
    table["accepted_by_recogniser"] = [
        int(trials.loc[trials["setting"] == name, "accepted"].sum()) for name in SETTINGS
    ]
    print(markdown_table(table, floatfmt=".3f"))


if __name__ == "__main__":
    main()
