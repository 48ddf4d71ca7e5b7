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

The protocol is the package's (``speech_commands.adapted_trials``; its ``under_chosen_warp``
gives the second setting). Prints, per grid, the table of ``tools/speech_levers.py`` (commands right, accepted, accepted
wrong, the paired difference from the recogniser with whole (voice, speed, colour) groups
resampled) for the recogniser, the unwarped N-best posterior and the two adapted settings.
The rule of §4.48 decides: adopt only with an interval above 0 on the development grid and no
fewer tuning commands right.

Usage: ``.venv/bin/python tools/speech_mllr.py [tuning|development|second-development] [--jobs N]
[--save CSV]`` (a grid of 324 commands: about 10 min at 2 jobs).
"""

from __future__ import annotations

import pandas as pd
from speech_levers import GRIDS, grid_arguments, lever_table

from nao_fusion.evaluation.tables import markdown_table
from nao_fusion.studies import speech_commands as sc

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


#: The notebook's setting names → this tool's (those of ``tools/speech_levers.py``).
NAMES = {
    sc.OURS: OURS,
    "N-best posterior": "no warp",
    sc.ADAPTED: "MLLR",
    sc.ADAPTED + " under the chosen warp": "MLLR under the chosen warp",
}


def grid_trials(voices, speeds, *, jobs: int) -> pd.DataFrame:
    """Every command of the grid heard by the recogniser, unwarped, and adapted both ways
    (``speech_commands.adapted_trials``), one row per (setting, command)."""
    settings = {name: sc.SETTINGS[name] for name in (sc.OURS, "N-best posterior")}
    trials = sc.recognition_trials(voices, speeds, settings=settings, jobs=jobs)
    adapted = [sc.adapted_trials(trials, under_chosen_warp=w, jobs=jobs) for w in (False, True)]
    out = pd.concat([trials, *adapted], ignore_index=True)
    return out.assign(setting=out["setting"].map(NAMES))


def main() -> None:
    args = grid_arguments(__doc__, GRIDS)
    voices, speeds = GRIDS[args.grid]
    trials = grid_trials(voices, speeds, jobs=args.jobs)
    if args.save:
        trials.to_csv(args.save, index=False)
    table = lever_table(trials, list(SETTINGS))
    table["accepted_by_recogniser"] = [
        int(trials.loc[trials["setting"] == name, "accepted"].sum()) for name in SETTINGS
    ]
    print(markdown_table(table, floatfmt=".3f"))


if __name__ == "__main__":
    main()
