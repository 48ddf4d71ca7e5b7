"""One more lever tried for the Lab fit: Lab in cylindrical form (h_ab, C*_ab, L*).

docs/design.md §4.49 reports it; it was not adopted. HSV's rule base, with one circular hue,
a saturation and a value, agrees with people best of the shipped fits; CIE LCh_ab has the
same shape (hue angle h = atan2(b*, a*), chroma C = hypot(a*, b*), lightness L*), so this
tool fits an HSV-shaped rule base on LCh inputs: eight hue labels (those of the HSV base),
three chroma labels (low, mid, high) and three lightness labels (dark, low, high); the cells
with C low or L dark are achromatic and keep no rule, as S low or V dark in HSV.

The package has no LCh space (the thesis's Lab base reads L, a, b: docs/thesis.md §2.4.1), so
this tool registers one **for its own run only**: the per-space settings of
``naming_fit`` and the input conversion are extended in this process, nothing is written.
Every trial is then scored as the package scores a setting: ``naming_fit.choose_iterations``
with the per-name vote (the setting both shipped fits chose), up to 6 Powell iterations,
five stratified folds repeated five times (seeds 1-5) inside the calibration half of the
xkcd names. The evaluation half is never used.

Two starts of the hue labels, both chosen before any score was seen:

* **HSV's crossovers mapped**: each ramp end of the shipped HSV base's hue labels, mapped
  to the LCh hue of the fully saturated colour of that HSV hue;
* **from the names**: crossovers halfway between the circular median LCh hues of the
  calibration names of adjacent colours (magenta's label takes pink's names), ramp
  half-widths a quarter of the gap.

Chroma starts at crossovers 10 and 40 (half-widths 5 and 12), lightness at 15 and 55 (5 and
12), for both. Prints a markdown table: the best cross-validated agreement, the iteration
count that reaches it, each repeat's best, and the agreement after each iteration count.
Usage: ``.venv/bin/python tools/lab_lch_lever.py [--jobs N]`` (about 12 min at 2 jobs on the
machines of docs/design.md §4.49).
"""

from __future__ import annotations

import argparse
import colorsys

import numpy as np

from nao_fusion.core import colours, rulebases
from nao_fusion.core.fuzzy import LinguisticVariable, MembershipFunction, SugenoSystem
from nao_fusion.data import naming
from nao_fusion.studies import naming_fit

SPACE = "lch"
CHROMA = {"crossovers": (10.0, 40.0), "half_widths": (5.0, 12.0)}
LIGHTNESS = {"crossovers": (15.0, 55.0), "half_widths": (5.0, 12.0)}
#: Calibration colour whose names place each hue label (the "from the names" start).
HUE_LABEL_COLOUR = {"magenta": "pink"}
MAX_ITERATIONS = 6
#: The shipped HSV base's hue variable: the labels every LCh start keeps.
HSV_HUE = rulebases.load("hsv").variables[0]


def to_lch(image, *, order: str = "rgb") -> np.ndarray:
    """(h_ab in degrees [0, 360), C*_ab, L*) of an sRGB image, shape (..., 3)."""
    lab = colours.to_lab(image, order=order)
    hue = np.rad2deg(np.arctan2(lab[..., 2], lab[..., 1])) % 360.0
    return np.stack([hue, np.hypot(lab[..., 1], lab[..., 2]), lab[..., 0]], axis=-1)


def _register_lch() -> None:
    """Give ``naming_fit`` an LCh space in this process (see the module docstring)."""
    inputs_from_rgb = SugenoSystem.inputs_from_rgb

    def inputs(self, image, *, order="rgb"):
        return (
            to_lch(image, order=order)
            if self.space == SPACE
            else inputs_from_rgb(self, image, order=order)
        )

    SugenoSystem.inputs_from_rgb = inputs
    naming_fit._SKIP[SPACE] = lambda label: label["C"] == "low" or label["L"] == "dark"
    naming_fit._SKIP_LABELS[SPACE] = {"C": "low", "L": "dark"}
    naming_fit._MIN_SUPPORT[SPACE] = naming_fit._MIN_SUPPORT["lab"]
    naming_fit.MERGE_ALONG[SPACE] = None
    load, fit = rulebases.load, naming_fit.fit_rule_base
    reader = SugenoSystem(_start_mapped(), ["h is red -> red"], name=SPACE, space=SPACE)
    naming_fit.rulebases.load = lambda name: reader if name == SPACE else load(name)

    def fit_rule_base(space, calibration=None, **kw):
        if space == SPACE:
            kw.setdefault("max_rules", 80)  # Lab's limit
        return fit(space, calibration, **kw)

    naming_fit.fit_rule_base = fit_rule_base


def _hue_variable(crossovers, half_widths) -> LinguisticVariable:
    """HSV's hue labels as circular trapezoids with these crossovers and ramp half-widths.

    Built directly, not through ``naming_fit.partition_variables``: that one rebuilds the
    crossovers by a cumulative sum, whose last-digit differences move Powell's path enough to
    change the table (0.804 became 0.805 when tried)."""
    labels = HSV_HUE.labels
    terms = {}
    for k, label in enumerate(labels):
        ends = (
            crossovers[k - 1] - half_widths[k - 1],
            crossovers[k - 1] + half_widths[k - 1],
            crossovers[k] - half_widths[k],
            crossovers[k] + half_widths[k],
        )
        terms[label] = MembershipFunction(
            "circular_trapezoid", tuple(float(v % 360.0) for v in ends), 360.0
        )
    return LinguisticVariable("h", terms, "degree", (0.0, 360.0), True)


def _chroma_lightness() -> list[LinguisticVariable]:
    return [
        naming_fit.linear_partition(
            "C", ["low", "mid", "high"], **CHROMA, unit="CIE C*ab", value_range=(0.0, 150.0)
        ),
        naming_fit.linear_partition(
            "L", ["dark", "low", "high"], **LIGHTNESS, unit="CIE L*", value_range=(0.0, 100.0)
        ),
    ]


def _lch_hue_of_hsv_hue(hue_deg: float) -> float:
    rgb = np.array(colorsys.hsv_to_rgb((hue_deg % 360.0) / 360.0, 1.0, 1.0))
    return float(to_lch(rgb)[0])


def _start_mapped() -> list[LinguisticVariable]:
    """HSV's hue crossovers, each ramp end mapped to LCh hue."""
    crossovers, half_widths = naming_fit._variable_start(HSV_HUE)
    xs, ws = [], []
    for x, w in zip(crossovers, half_widths, strict=True):
        low, high = _lch_hue_of_hsv_hue(x - w), _lch_hue_of_hsv_hue(x + w)
        high = low + (high - low) % 360.0
        xs.append(((low + high) / 2) % 360.0)
        ws.append(max((high - low) / 2, 1.0))
    return [_hue_variable(xs, ws), *_chroma_lightness()]


def _start_from_names(calibration) -> list[LinguisticVariable]:
    """Crossovers halfway between adjacent colours' circular median hues."""
    labels = HSV_HUE.labels
    hue = np.deg2rad(to_lch(naming.rgb_array(calibration))[:, 0])
    truth = calibration["truth"].to_numpy()
    medians = []
    for label in labels:
        k = colours.COLOURS.index(HUE_LABEL_COLOUR.get(label, label))
        h = hue[truth == k]
        medians.append(np.rad2deg(np.arctan2(np.median(np.sin(h)), np.median(np.cos(h)))))
    xs, ws = [], []
    for k in range(len(labels)):
        gap = (medians[(k + 1) % len(labels)] - medians[k]) % 360.0
        xs.append((medians[k] + gap / 2) % 360.0)
        ws.append(gap / 4)
    return [_hue_variable(xs, ws), *_chroma_lightness()]


# At import, so that the workers ``choose_iterations`` spawns (which import this module) have it.
_register_lch()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    jobs = parser.parse_args().jobs
    cal = naming.split()[0]
    starts = {
        "HSV's crossovers mapped": _start_mapped(),
        "from the names": _start_from_names(cal),
    }
    print("| LCh start | agreement | iterations | by repeat | by iterations (0, 1, …) |")
    print("|---|---|---|---|---|")
    for name, start in starts.items():
        table = naming_fit.choose_iterations(
            SPACE, cal, balance=False, maxiter=MAX_ITERATIONS, jobs=jobs, start=start
        )
        by_repeat = np.max(table.attrs["by_repeat"], axis=1)
        print(
            f"| {name} | {table['agreement'].max():.3f} | {table.attrs['chosen']} | "
            f"{', '.join(f'{v:.3f}' for v in by_repeat)} | "
            f"{', '.join(f'{v:.3f}' for v in table['agreement'])} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
