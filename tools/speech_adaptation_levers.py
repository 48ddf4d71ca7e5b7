"""Refinements of the adopted speaker adaptation, measured off the held-out voices.

The adopted setting (docs/design.md §4.56) moves the model's means by one global MLLR
transform per voice, estimated without labels on the voice's other commands. Three
refinements are measured against it here, each leave one out as it is:

* **"MLLR, broad classes"**: one transform per broad phonetic class of codebooks
  (``adaptation.class_means``: vowels, consonants, silence and noise; a class with fewer than
  ``adaptation.CLASS_MIN_FRAMES`` aligned frames keeps the global transform);
* **"MLLR + MAP, τ = 10" and "τ = 40"**: maximum a posteriori means over the MLLR-moved ones
  (``MllrStatistics.map_means``), so that each phone's codebook can move on its own;
* **"MLLR, true transcripts"**: the global transform estimated on the same commands (the
  voice's others) aligned to the phrases **said** instead of those the recogniser kept: as if
  the robot had been told what each was (an enrolment). The data are the adopted setting's,
  only the transcripts differ, so this measures what the recogniser's own errors cost it.

The first two are decoded from a copy of the model (``adaptation.write_model``,
``Recogniser(model=...)``), since PocketSphinx applies one global transform only. Prints, for
each setting, commands right, accepted, the errors by voice, and the paired difference from
"MLLR" (``speech_commands.paired_settings``: whole (voice, speed, colour) groups resampled),
with the commands it mends and breaks. The rule of §4.48, read against the adopted setting:
adopt only with an interval above 0 on the development grid.

Usage: ``.venv/bin/python tools/speech_adaptation_levers.py [tuning|development|second-development]
[--jobs N] [--save CSV]`` (a grid of 324 commands: about 7 min at 2 jobs).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import pandas as pd
from speech_levers import grid_arguments, lever_table
from speech_mllr import GRIDS

from nao_fusion.data.registry import run_jobs
from nao_fusion.evaluation.tables import markdown_table
from nao_fusion.speech import adaptation, recognition
from nao_fusion.studies import speech_commands as sc

MLLR = "MLLR"
CLASSES = "MLLR, broad classes"
TAUS = (10.0, 40.0)
TRUE = "MLLR, true transcripts"
SETTINGS = (sc.OURS, MLLR, CLASSES, *(f"MLLR + MAP, τ = {t:g}" for t in TAUS), TRUE)


def _levers_of(item: tuple) -> list[dict]:
    """One voice's commands, each heard with every refinement (leave one out)."""
    voice, commands = item
    model = adaptation.AcousticModel.load()
    audio, stats = sc._voice_statistics(voice, commands, model)
    true = [(s, c, colour, c.replace("…", colour), w) for s, c, colour, _, w in commands]
    _, true_stats = sc._voice_statistics(voice, true, model)
    zero = adaptation.MllrStatistics.zeros(model)
    total = sum(stats, zero)
    true_total = sum(true_stats, zero)
    rows = []
    with tempfile.TemporaryDirectory(prefix="nao-fusion-levers-") as tmp:
        for i, (speed, carrier, colour, _, _) in enumerate(commands):
            others = total - stats[i]
            transform = others.transform(model)
            moved = transform.apply(model.means)
            heard_by = {
                MLLR: {"mllr": transform.write(Path(tmp) / f"{i}.mllr")},
                CLASSES: {
                    "model": adaptation.write_model(
                        adaptation.class_means(others, model), Path(tmp) / f"{i}-classes"
                    )
                },
                TRUE: {
                    "mllr": (true_total - true_stats[i])
                    .transform(model)
                    .write(Path(tmp) / f"{i}-t.mllr")
                },
            }
            for tau in TAUS:
                means = others.map_means(moved, tau)
                path = adaptation.write_model(means, Path(tmp) / f"{i}-map-{tau:g}")
                heard_by[f"MLLR + MAP, τ = {tau:g}"] = {"model": path}
            for name in SETTINGS[1:]:
                heard = recognition.Recogniser(warps=(1.0,), **heard_by[name]).recognise(*audio[i])
                recognition.clear_decoders()  # every model is used once
                rows.append(sc._trial_row(name, voice, speed, carrier, colour, heard))
    return rows


def grid_trials(voices, speeds, *, jobs: int, levers=_levers_of) -> pd.DataFrame:
    """Every command of the grid heard by the recogniser and, voice by voice, by ``levers``
    (a function of ``(voice, commands)`` giving that voice's rows: default every setting of
    :data:`SETTINGS`), one row per (setting, command)."""
    trials = sc.recognition_trials(
        voices, speeds, settings={sc.OURS: sc.SETTINGS[sc.OURS]}, jobs=jobs
    )
    ours = sc._adapted_commands(trials)
    items = [(v, sc._command_tuples(g)) for v, g in ours.groupby("voice", sort=False)]
    groups = run_jobs(levers, items, jobs=jobs, progress=True, desc="voices", unit="voice")
    return pd.concat([trials, pd.DataFrame([r for g in groups for r in g])], ignore_index=True)


def table(trials: pd.DataFrame, settings=SETTINGS) -> pd.DataFrame:
    """Per setting of ``settings``: ``speech_levers.lever_table`` against :data:`MLLR`, with
    the commands the recogniser accepted (its confidence and fit tests)."""
    out = lever_table(trials, list(settings), reference=MLLR)
    accepted = trials.groupby("setting")["accepted"].sum()
    return out.assign(accepted_by_recogniser=[int(accepted[name]) for name in settings])


def main() -> None:
    args = grid_arguments(__doc__, GRIDS, default="development")
    voices, speeds = GRIDS[args.grid]
    trials = grid_trials(voices, speeds, jobs=args.jobs)
    if args.save:
        trials.to_csv(args.save, index=False)
    print(markdown_table(table(trials), floatfmt=".3f"))


if __name__ == "__main__":
    main()
