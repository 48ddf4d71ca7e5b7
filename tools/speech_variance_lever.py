"""A variance transform on top of the adopted speaker adaptation, measured off the held-out voices.

The adopted setting (docs/design.md §4.56) moves the model's means by one global MLLR
transform per voice and keeps its variances. Gales & Woodland's variance adaptation within
the MLLR framework (Computer Speech and Language 10(4), 1996) adds a transform of the
variances; with one diagonal transform shared by every Gaussian it is one scale per stream
and dimension (``MllrStatistics.variance_scales``), estimated on the same statistics (the
voice's other commands, leave one out, the recogniser's own transcripts) after the mean
transform. "MLLR + variances" is decoded from a copy of the model with the moved means and
the scaled variances (``adaptation.write_model``).

Prints, for the recogniser, "MLLR" and "MLLR + variances": commands right, accepted, the
errors by voice, and the paired difference from "MLLR" (whole (voice, speed, colour) groups
resampled) with the commands mended and broken. The rule of §4.48, read against the adopted
setting: adopt only with an interval above 0 on a development grid and no fewer tuning
commands right.

Usage: ``.venv/bin/python tools/speech_variance_lever.py [tuning|development|second-development]
[--jobs N] [--save CSV]``.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from speech_adaptation_levers import MLLR, grid_trials, table
from speech_levers import grid_arguments
from speech_mllr import GRIDS

from nao_fusion.evaluation.tables import markdown_table
from nao_fusion.speech import adaptation, recognition
from nao_fusion.studies import speech_commands as sc

VARIANCES = "MLLR + variances"
SETTINGS = (sc.OURS, MLLR, VARIANCES)


def _variances_of(item: tuple) -> list[dict]:
    """One voice's commands, each heard adapted with and without the variance scales."""
    voice, commands = item
    model = adaptation.AcousticModel.load()
    audio, stats = sc._voice_statistics(voice, commands, model, second_order=True)
    total = sum(stats, adaptation.MllrStatistics.zeros(model, second_order=True))
    rows = []
    with tempfile.TemporaryDirectory(prefix="nao-fusion-variances-") as tmp:
        for i, (speed, carrier, colour, _, _) in enumerate(commands):
            others = total - stats[i]
            transform = others.transform(model)
            scales = others.variance_scales(model, transform)
            variances = model.variances * scales[None, :, None, :]
            heard_by = {
                MLLR: {"mllr": transform.write(Path(tmp) / f"{i}.mllr")},
                VARIANCES: {
                    "model": adaptation.write_model(
                        transform.apply(model.means), Path(tmp) / f"{i}-var", variances=variances
                    )
                },
            }
            for name in SETTINGS[1:]:
                heard = recognition.Recogniser(warps=(1.0,), **heard_by[name]).recognise(*audio[i])
                recognition.clear_decoders()  # every model is used once
                row = sc._trial_row(name, voice, speed, carrier, colour, heard)
                if name == VARIANCES:
                    row["scale_c0"] = round(float(scales[0, 0]), 4)
                    row["scale_mean"] = round(float(scales.mean()), 4)
                rows.append(row)
    return rows


def main() -> None:
    args = grid_arguments(__doc__, GRIDS, default="development")
    voices, speeds = GRIDS[args.grid]
    trials = grid_trials(voices, speeds, jobs=args.jobs, levers=_variances_of)
    if args.save:
        trials.to_csv(args.save, index=False)
    print(markdown_table(table(trials, SETTINGS), floatfmt=".3f"))
    scales = trials.loc[trials["setting"] == VARIANCES, ["voice", "scale_c0", "scale_mean"]]
    print(markdown_table(scales.groupby("voice").mean().reset_index(), floatfmt=".3f"))


if __name__ == "__main__":
    main()
