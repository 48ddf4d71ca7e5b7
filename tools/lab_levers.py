"""Levers tried for the Lab fit after the merge along lightness, inside the calibration half.

docs/design.md §4.49 reports them; none was adopted. Every lever is a different start of the
same fit (``naming_fit.fit_rule_base(start=...)``: labels and breakpoints), scored as the
package's own selection scores a setting: ``naming_fit.choose_iterations`` with the per-name
vote, rules merged along L, one Powell iteration, five stratified folds repeated five times
(seeds 1-5) inside the calibration half of the xkcd names. The evaluation half is never used.

* **finer a*/b* grids**: more labels on a* and b*, started from evenly placed crossovers
  with one ramp half-width (6, or less where two crossovers are closer than 13);
* **other starting widths**: the shipped crossovers with one half-width for every ramp of
  a* and b*.

The shipped start is the first row. Prints a markdown table: the cross-validated agreement
after one iteration, each repeat's agreement, and the rule counts at the start (fitted on the
whole calibration half, as a guide to the 80-rule limit).
Usage: ``.venv/bin/python tools/lab_levers.py [--jobs N]`` (about 25 min at 2 jobs on the
machines of docs/design.md §4.49).
"""

from __future__ import annotations

import argparse

import numpy as np

from nao_fusion.core import rulebases
from nao_fusion.data import naming
from nao_fusion.studies import naming_fit

#: The shipped base's crossovers on a* and b* (the midpoints of its ramps).
SHIPPED_CROSSOVERS = (-40.0, -9.5, 9.5, 32.5, 62.5)
#: Finer grids: (a* crossovers, b* crossovers), half-width 6 (capped by the spacing).
FINER = {
    "7 × 7 labels": ((-40, -20, -6, 8, 25, 50), (-40, -20, -6, 8, 25, 50)),
    "8 × 6 labels": ((-45, -25, -8, 6, 18, 35, 60), SHIPPED_CROSSOVERS),
    "8 × 8 labels": ((-45, -25, -12, -4, 8, 25, 50), (-45, -25, -12, -4, 8, 25, 50)),
}
#: One half-width for every a* and b* ramp, on the shipped crossovers.
WIDTHS = (3.0, 5.0, 6.0, 7.0, 9.0)


def _labels(crossovers, below: str, above: str) -> list[str]:
    """Labels around the one holding 0, which is ``zero`` (the achromatic test reads it)."""
    n_below = int(np.searchsorted(crossovers, 0.0))
    n = len(crossovers) + 1
    return [
        "zero"
        if k == n_below
        else (f"{below}{n_below - k}" if k < n_below else f"{above}{k - n_below}")
        for k in range(n)
    ]


def grid_start(a_crossovers, b_crossovers, half_width: float) -> list:
    """The Lab start with a* and b* re-partitioned (L as shipped)."""
    lightness = rulebases.load("lab").variables[0]
    out = [lightness]
    for name, xs, below, above in (
        ("a", a_crossovers, "green", "red"),
        ("b", b_crossovers, "blue", "yellow"),
    ):
        xs = np.asarray(xs, dtype=np.float64)
        width = min(half_width, float(np.diff(xs).min()) / 2 - 0.5)
        out.append(
            naming_fit.linear_partition(
                name,
                _labels(xs, below, above),
                xs,
                width,
                unit=f"CIE {name}*",
                value_range=(-128.0, 128.0),
            )
        )
    return out


def score(start, calibration, jobs: int) -> dict:
    cv = naming_fit.choose_iterations(
        "lab", calibration, maxiter=1, balance=False, merge=True, start=start, jobs=jobs
    )
    row = cv.loc[cv["iterations"] == 1].iloc[0]
    theta = naming_fit._theta_start(naming_fit.start_variables("lab", start))
    rules = len(
        naming_fit.system_at(
            "lab", theta, calibration, balance=False, merge=True, start=start
        ).rules
    )
    return {
        "agreement": float(row["agreement"]),
        "repeats": [r[1] for r in cv.attrs["by_repeat"]],
        "rules": rules,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    cal = naming.split()[0]
    starts = {"shipped (6 × 6 labels, its widths)": None}
    starts.update({name: grid_start(a, b, 6.0) for name, (a, b) in FINER.items()})
    starts.update(
        {
            f"shipped crossovers, half-width {w:g}": grid_start(
                SHIPPED_CROSSOVERS, SHIPPED_CROSSOVERS, w
            )
            for w in WIDTHS
        }
    )
    print("| start | agreement (5 × 5 CV) | repeats | rules at the start |")
    print("|---|---|---|---|")
    for name, start in starts.items():
        result = score(start, cal, args.jobs)
        repeats = ", ".join(f"{v:.3f}" for v in result["repeats"])
        print(f"| {name} | {result['agreement']:.3f} | {repeats} | {result['rules']} |", flush=True)


if __name__ == "__main__":
    main()
