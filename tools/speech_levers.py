"""Levers tried against the recogniser's remaining errors, measured on the tuning voices.

Every remaining error of the recogniser (notebook 08) is a colour heard as "blue", the
shortest colour word. Two families of levers, neither adopted (docs/design.md §4.48):

* a **phone-count bonus** β (nats per phone) added to every phrase's score before the
  posterior: PocketSphinx's phone insertion penalty, read backwards; β = 0 is the recogniser;
* **other uses of the warps** than aligning under the warp of best phone loop (ours): no
  warp; the best (phrase, warp) pair; the posterior summed over the warps, uniformly or
  weighted by the phone loop's posterior of the warp; the best ratio of phrase to phone loop
  over the warps.

Each utterance is decoded under every warp once (``Recogniser.warp_scores``) and every lever
is a different decision on the same scores. Prints one markdown table per family: commands
right, accepted and accepted wrong (confidence ≥ ``CONFIDENCE_THRESHOLD``; the out-of-grammar
fit is not applied), and the errors by voice. Only the tuning grid is measured,
so that nothing here is chosen on the held-out voices.
Usage: ``.venv/bin/python tools/speech_levers.py [--jobs N]`` (about 4 min at 2 jobs).
"""

from __future__ import annotations

import argparse
import collections
import itertools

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


def _scores_of(item: tuple) -> list[dict]:
    """Every command of one (voice, speed), decoded under every warp."""
    voice, speed = item
    rec = recognition.Recogniser()
    rows = []
    for carrier, term in itertools.product(recognition.CARRIERS, colours.COLOURS):
        rate, samples = synthesis.synthesise(carrier.format(colour=term), voice, speed)
        scores, loops, _ = rec.warp_scores(rec.decoder_audio(samples, rate))
        rows.append({"voice": voice, "colour": term, "scores": scores, "loops": loops})
    return rows


def warp_rules(scores: np.ndarray, loops: np.ndarray) -> dict[str, np.ndarray]:
    """Unnormalised log-posteriors of the phrases under each way of using the warps.

    ``scores`` (n_warps, n_phrases) and ``loops`` (n_warps,) as ``Recogniser.warp_scores``
    returns them, for :data:`recognition.WARPS`.
    """
    z = scores / recognition.ACOUSTIC_SCALE
    warp_prior = loops / recognition.ACOUSTIC_SCALE
    warp_prior = warp_prior - logsumexp(warp_prior)
    with np.errstate(invalid="ignore"):
        ratio = (scores - loops[:, None]) / recognition.ACOUSTIC_SCALE
    return {
        "warp of best phone loop (ours)": z[int(np.argmax(loops))],
        "no warp": z[recognition.WARPS.index(1.0)],
        "best (phrase, warp)": z.max(axis=0),
        "summed over warps": logsumexp(z, axis=0),
        "summed, weighted by the phone loop": logsumexp(z + warp_prior[:, None], axis=0),
        "best ratio to the phone loop": np.nan_to_num(ratio, nan=-np.inf).max(axis=0),
    }


def _tally(decisions: list[tuple[str, str, str, float]]) -> dict:
    """Counts of ``(voice, said, heard, confidence)`` decisions."""
    wrong = collections.Counter(v for v, said, heard, _ in decisions if heard != said)
    return {
        "n": len(decisions),
        "right": sum(heard == said for _, said, heard, _ in decisions),
        "accepted": sum(
            heard == said and c >= recognition.CONFIDENCE_THRESHOLD
            for _, said, heard, c in decisions
        ),
        "accepted_wrong": sum(
            heard != said and c >= recognition.CONFIDENCE_THRESHOLD
            for _, said, heard, c in decisions
        ),
        "errors_by_voice": ", ".join(f"{v} {k}" for v, k in sorted(wrong.items())) or "none",
    }


def levers(rows: list[dict]) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The two tables (bonus, warp rule) over the decoded ``rows``."""
    rec = recognition.Recogniser()
    phones = rec.phrase_phones()

    def decision(row, z):
        colour, _, posteriors = rec.decide(z)
        return row["voice"], row["colour"], colour, posteriors[colour]

    ours = [warp_rules(r["scores"], r["loops"])["warp of best phone loop (ours)"] for r in rows]
    bonus = pd.DataFrame(
        [
            {
                "bonus_nats_per_phone": beta,
                **_tally(
                    [
                        decision(r, z + beta * phones / recognition.ACOUSTIC_SCALE)
                        for r, z in zip(rows, ours, strict=True)
                    ]
                ),
            }
            for beta in BONUSES
        ]
    )
    by_rule = collections.defaultdict(list)
    for r in rows:
        for name, z in warp_rules(r["scores"], r["loops"]).items():
            by_rule[name].append(decision(r, z))
    rules = pd.DataFrame([{"rule": name, **_tally(d)} for name, d in by_rule.items()])
    return bonus, rules


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    items = [(v, int(s)) for v, s in itertools.product(sc.VOICES, sc.SPEEDS)]
    groups = run_jobs(
        _scores_of, items, jobs=args.jobs, progress=True, desc="tuning voices", unit="voice"
    )
    bonus, rules = levers([r for g in groups for r in g])
    print(markdown_table(bonus, floatfmt="g"))
    print()
    print(markdown_table(rules, floatfmt="g"))


if __name__ == "__main__":
    main()
