"""Levers tried against the recogniser's remaining errors, measured off the held-out voices.

Every remaining error of the recogniser (notebook 08) is a colour heard as "blue", the
shortest colour word. Two families of levers, neither adopted (docs/design.md §4.48):

* a **phone-count bonus** β (nats per phone) added to every phrase's score before the
  posterior: PocketSphinx's phone insertion penalty, read backwards; β = 0 is the recogniser;
* **other uses of the warps** than aligning under the warp of best phone loop (ours): no
  warp; the best (phrase, warp) pair; the posterior summed over the warps, uniformly or
  weighted by the phone loop's posterior of the warp; the best ratio of phrase to phone loop
  over the warps; ours over a wider range of warps (:data:`DECODED_WARPS`).

Each utterance is decoded under every warp once (``Recogniser.warp_scores``) and every lever
is a different decision on the same scores. Prints one markdown table per family: commands
right, accepted and accepted wrong (confidence ≥ ``CONFIDENCE_THRESHOLD``; the out-of-grammar
fit is not applied), the errors by voice, and the paired difference from the recogniser with
its 95 % interval (``speech_commands.paired_settings``: whole (voice, speed, colour) groups
resampled); the rate has its Wilson interval, as notebook 08's rates.

Two grids: ``tuning`` (notebook 08's tuning voices and speeds) and ``development`` (voices and
speeds in neither of notebook 08's grids, :data:`DEVELOPMENT_VOICES`). The held-out voices are
never decoded here, so that nothing is chosen on them.
Usage: ``.venv/bin/python tools/speech_levers.py [tuning|development] [--jobs N] [--save CSV]``
(the development grid: about 12 min at 2 jobs on a machine where ``nao-fusion bench speech``
times the recogniser at about 1 s per utterance).
"""

from __future__ import annotations

import argparse
import collections
import itertools
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.special import logsumexp

from nao_fusion.core import colours
from nao_fusion.data.registry import run_jobs
from nao_fusion.evaluation.tables import markdown_table
from nao_fusion.speech import recognition, synthesis
from nao_fusion.studies import speech_commands as sc

#: Phone-count bonuses tried (nats per phone).
BONUSES = (-10.0, -5.0, 0.0, 2.0, 5.0, 10.0, 20.0, 40.0)

#: The warp factors decoded: the recogniser's (:data:`recognition.WARPS`) and two more on
#: each side, to see whether a wider range would change the choice.
DECODED_WARPS = (0.8, 0.84, *recognition.WARPS, 1.16, 1.2)

#: A development grid: voices and speeds in neither of notebook 08's grids.
DEVELOPMENT_VOICES = (
    "en-gb-scotland",
    "en-gb-x-rp",
    "en-gb-x-gbclan",
    "en-029",
    "en-us+f1",
    "en-gb+f2",
)
DEVELOPMENT_SPEEDS = (150, 205)

GRIDS = {
    "tuning": (sc.VOICES, sc.SPEEDS),
    "development": (DEVELOPMENT_VOICES, DEVELOPMENT_SPEEDS),
}

OURS = "warp of best phone loop (ours)"


def _scores_of(item: tuple) -> list[dict]:
    """Every command of one (voice, speed), decoded under every warp of :data:`DECODED_WARPS`."""
    voice, speed = item
    rec = recognition.Recogniser(warps=DECODED_WARPS)
    rows = []
    for carrier, term in itertools.product(recognition.CARRIERS, colours.COLOURS):
        rate, samples = synthesis.synthesise(carrier.format(colour=term), voice, speed)
        scores, loops, _ = rec.warp_scores(rec.decoder_audio(samples, rate))
        rows.append(
            {
                "voice": voice,
                "speed_wpm": speed,
                "carrier": carrier,
                "colour": term,
                "scores": scores,
                "loops": loops,
            }
        )
    return rows


def warp_rules(scores: np.ndarray, loops: np.ndarray) -> dict[str, np.ndarray]:
    """Unnormalised log-posteriors of the phrases under each way of using the warps.

    ``scores`` (n_warps, n_phrases) and ``loops`` (n_warps,) as ``Recogniser.warp_scores``
    returns them for :data:`DECODED_WARPS`, of which every rule uses the recogniser's
    :data:`recognition.WARPS` only.
    """
    z_all = scores / recognition.ACOUSTIC_SCALE
    ours = [DECODED_WARPS.index(w) for w in recognition.WARPS]
    scores, loops, z = scores[ours], loops[ours], z_all[ours]
    warp_prior = loops / recognition.ACOUSTIC_SCALE
    warp_prior = warp_prior - logsumexp(warp_prior)
    finite = np.isfinite(scores) & np.isfinite(loops)[:, None]
    ratio = np.where(finite, scores - loops[:, None], -np.inf)
    return {
        OURS: z[int(np.argmax(loops))],
        "no warp": z[recognition.WARPS.index(1.0)],
        "best (phrase, warp)": z.max(axis=0),
        "summed over warps": logsumexp(z, axis=0),
        "summed, weighted by the phone loop": logsumexp(z + warp_prior[:, None], axis=0),
        "best ratio to the phone loop": ratio.max(axis=0) / recognition.ACOUSTIC_SCALE,
    }


def lever_trials(rows: list[dict]) -> pd.DataFrame:
    """One row per (lever, command): what each lever decides on the decoded ``rows``, in the
    columns of ``speech_commands.recognition_trials`` (``setting`` names the lever)."""
    rec = recognition.Recogniser()
    phones = rec.phrase_phones() / recognition.ACOUSTIC_SCALE
    wider = f"ours over {DECODED_WARPS[0]:g}–{DECODED_WARPS[-1]:g}"
    out = []
    for row in rows:
        levers = warp_rules(row["scores"], row["loops"])
        levers[wider] = row["scores"][int(np.argmax(row["loops"]))] / recognition.ACOUSTIC_SCALE
        for beta in BONUSES:
            levers[f"bonus {beta:g} nats/phone"] = levers[OURS] + beta * phones
        for name, z in levers.items():
            colour, _, posteriors = rec.decide(z)
            out.append(
                {
                    "setting": name,
                    **{k: row[k] for k in ("voice", "speed_wpm", "carrier", "colour")},
                    "heard": colour,
                    "confidence": posteriors[colour],
                    "correct": colour == row["colour"],
                }
            )
    return pd.DataFrame(out)


def lever_table(
    trials: pd.DataFrame, names: list[str], *, reference: str = OURS, n_boot: int = 2000
) -> pd.DataFrame:
    """Per lever of ``names``: counts (``accepted``: confidence at or above the threshold,
    the fit not applied), errors by voice, and the paired difference from ``reference``
    (``minus_reference``) with the commands it mends and breaks."""
    threshold = recognition.CONFIDENCE_THRESHOLD
    rows = []
    for name in names:
        t = trials[trials["setting"] == name]
        sure = t["confidence"] >= threshold
        wrong = collections.Counter(t.loc[~t["correct"], "voice"])
        low, high = sc.proportion_interval(int(t["correct"].sum()), len(t))  # Wilson, 95 %
        if name == reference:  # paired_settings refuses a setting paired with itself
            paired = {"difference": 0.0, "ci_low": 0.0, "ci_high": 0.0, "fixed": 0, "broken": 0}
        else:
            paired = sc.paired_settings(trials, name, reference, n_boot=n_boot)
        rows.append(
            {
                "lever": name,
                "n": len(t),
                "right": int(t["correct"].sum()),
                "accepted": int((t["correct"] & sure).sum()),
                "accepted_wrong": int((~t["correct"] & sure).sum()),
                "rate": float(t["correct"].mean()),
                "rate_low": low,
                "rate_high": high,
                "minus_reference": paired["difference"],
                "ci_low": paired["ci_low"],
                "ci_high": paired["ci_high"],
                "mended": paired["fixed"],
                "broken": paired["broken"],
                "errors_by_voice": ", ".join(f"{v} {k}" for v, k in sorted(wrong.items()))
                or "none",
            }
        )
    return pd.DataFrame(rows)


def grid_arguments(doc: str, grids: dict, default: str = "tuning") -> argparse.Namespace:
    """The command line the speech tools share: a grid of ``grids`` (default ``default``),
    ``--jobs`` and ``--save CSV`` (every decision); ``doc``'s first line describes it."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("grid", nargs="?", default=default, choices=sorted(grids))
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--save", type=Path, help="also write every decision (CSV)")
    return parser.parse_args()


def main() -> None:
    args = grid_arguments(__doc__, GRIDS)
    voices, speeds = GRIDS[args.grid]
    items = [(v, int(s)) for v, s in itertools.product(voices, speeds)]
    groups = run_jobs(
        _scores_of, items, jobs=args.jobs, progress=True, desc=f"{args.grid} voices", unit="voice"
    )
    trials = lever_trials([r for g in groups for r in g])
    if args.save:
        trials.to_csv(args.save, index=False)
    names = list(dict.fromkeys(trials["setting"]))
    bonuses = [n for n in names if n.startswith("bonus ")]
    print(markdown_table(lever_table(trials, bonuses), floatfmt=".3f"))
    print()
    print(markdown_table(lever_table(trials, [n for n in names if n not in bonuses])))


if __name__ == "__main__":
    main()
