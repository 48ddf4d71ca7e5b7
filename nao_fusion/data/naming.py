"""Real human colour naming (xkcd survey) and Munsell renotation chips, offline.

Two public data sets ship inside installed packages:

* **xkcd colour survey names** — matplotlib's ``XKCD_COLORS`` (949 names with the sRGB hex of
  the colour most often given that name; licence CC0, stated in matplotlib's
  ``_color_data.py``). No per-respondent answers exist offline (docs/design.md §7.3).
* **Munsell renotation** — colour-science's ``MUNSELL_COLOURS`` (CIE xyY under illuminant C,
  Y in percent), converted here to sRGB (CAT02 adaptation C → D65), HSV and CIE Lab.

The **labelled set** keeps an xkcd name whose head noun is one of the nine colour terms
(:func:`head_term`): "dark red" → red, "burnt orange" → orange, "blue with a hint of purple" →
blue. Its canonical CSV and SHA-256 are recorded in ``data_manifests/xkcd_names.toml`` by
:func:`write_manifest`, never typed by hand; :func:`verify_manifest` re-derives and compares.

Split (our choice; thesis: not available): :func:`split` is a seeded, per-colour stratified
half split. The **calibration** half (seed 0) is the only data the shipped rule bases were
tuned on; the **evaluation** half is held out and used only for the reported agreement.
"""

from __future__ import annotations

import hashlib
import io
import re
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd

from nao_fusion import config
from nao_fusion.core import colours

__all__ = [
    "ACHROMATIC_HEADS",
    "ISH_FORMS",
    "MANIFEST_PATH",
    "canonical_csv",
    "head_term",
    "manifest",
    "munsell_chips",
    "split",
    "verify_manifest",
    "write_manifest",
    "xkcd_achromatic",
    "xkcd_labelled",
    "xkcd_names",
]

MANIFEST_PATH = config.MANIFEST_DIR / "xkcd_names.toml"

#: Stand-alone "-ish" names and the term they hedge: "purplish" alone names a purple.
#: (As a modifier, "greenish blue", the -ish word is not the head and is ignored.)
ISH_FORMS: dict[str, str] = {
    "bluish": "blue",
    "purplish": "purple",
    "purpleish": "purple",
    "pinkish": "pink",
    "reddish": "red",
    "brownish": "brown",
    "orangish": "orange",
    "orangeish": "orange",
    "yellowish": "yellow",
    "greenish": "green",
}

#: Heads that name achromatic colours (used for the "no colour" check, not in the labelled set).
ACHROMATIC_HEADS: tuple[str, ...] = ("grey", "gray", "greyish", "white", "black")

SPLIT_SEED = 0
SPLIT_FRACTION = 0.5


def head_term(name: str) -> str | None:
    """The colour term named by an xkcd colour name's head noun, or None.

    Rules (our choice, applied in order):

    1. lower-case; text after " with " is a qualifier ("blue with a hint of purple" → "blue");
    2. a blend written with "/" ("green/yellow") is ambiguous → None;
    3. the head is the last word; if it is one of the nine terms, that term;
    4. a stand-alone "-ish" head ("purplish", "reddish") → its base term (:data:`ISH_FORMS`);
    5. anything else (grey, teal, violet, "darkgreen", …) → None.
    """
    if not isinstance(name, str):
        raise TypeError(f"name: expected a str, got {type(name).__name__}")
    text = name.strip().lower().split(" with ")[0]
    if "/" in text:
        return None
    words = re.split(r"\s+", text.strip())
    if not words or not words[-1]:
        return None
    head = words[-1]
    if head in colours.COLOURS:
        return head
    return ISH_FORMS.get(head)


def xkcd_names() -> pd.DataFrame:
    """All 949 xkcd names: columns ``name``, ``hex``, ``r``, ``g``, ``b`` (uint8), sorted by name."""
    from matplotlib.colors import XKCD_COLORS

    rows = []
    for key, hexcode in XKCD_COLORS.items():
        h = hexcode.lstrip("#").lower()
        rows.append((key.removeprefix("xkcd:"), "#" + h, int(h[0:2], 16), int(h[2:4], 16)))
        rows[-1] = (*rows[-1], int(h[4:6], 16))
    df = pd.DataFrame(rows, columns=["name", "hex", "r", "g", "b"])
    df[["r", "g", "b"]] = df[["r", "g", "b"]].astype(np.uint8)
    return df.sort_values("name", kind="stable").reset_index(drop=True)


def xkcd_labelled() -> pd.DataFrame:
    """The labelled set: xkcd names whose head is one of the nine terms.

    Returns
    -------
    DataFrame
        Columns ``name``, ``hex``, ``r``, ``g``, ``b`` (uint8 sRGB), ``colour`` (term),
        ``truth`` (index into :data:`nao_fusion.core.colours.COLOURS`); sorted by name.
    """
    df = xkcd_names()
    df["colour"] = [head_term(n) for n in df["name"]]
    df = df[df["colour"].notna()].reset_index(drop=True)
    df["truth"] = [colours.colour_index(c) for c in df["colour"]]
    return df


def xkcd_achromatic() -> pd.DataFrame:
    """xkcd names with an achromatic head (grey, gray, white, black): where "no colour" is right."""
    df = xkcd_names()
    last = df["name"].str.lower().str.split().str[-1]
    return df[last.isin(ACHROMATIC_HEADS) & ~df["name"].str.contains("/")].reset_index(drop=True)


def rgb_array(df: pd.DataFrame) -> np.ndarray:
    """The (N, 3) uint8 sRGB array of a name table."""
    return df[["r", "g", "b"]].to_numpy(dtype=np.uint8)


def split(
    df: pd.DataFrame | None = None, *, seed: int = SPLIT_SEED, fraction: float = SPLIT_FRACTION
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Seeded split of the labelled set, stratified by colour: (calibration, evaluation).

    Within each colour the rows are shuffled by ``numpy.random.default_rng(seed)`` and the
    first ``ceil(fraction · n)`` go to calibration. With the defaults, the calibration half is
    what the shipped rule bases were tuned on; the evaluation half is held out.
    """
    if not 0 < fraction < 1:
        raise ValueError(f"fraction: expected a number in (0, 1), got {fraction}")
    df = xkcd_labelled() if df is None else df
    rng = np.random.default_rng(seed)
    calib = np.zeros(len(df), dtype=bool)
    for term in colours.COLOURS:
        idx = np.flatnonzero(df["colour"].to_numpy() == term)
        if idx.size == 0:
            continue
        perm = rng.permutation(idx)
        calib[perm[: int(np.ceil(fraction * idx.size))]] = True
    return df[calib].reset_index(drop=True), df[~calib].reset_index(drop=True)


def canonical_csv(df: pd.DataFrame | None = None) -> bytes:
    """Canonical CSV bytes of the labelled set (columns name, hex, colour; sorted; LF; UTF-8)."""
    df = xkcd_labelled() if df is None else df
    table = df[["name", "hex", "colour"]].sort_values("name", kind="stable")
    buf = io.StringIO()
    table.to_csv(buf, index=False, lineterminator="\n")
    return buf.getvalue().encode("utf-8")


def manifest() -> dict:
    """The manifest content derived from the installed matplotlib (source, rule, counts, sha256)."""
    import matplotlib

    df = xkcd_labelled()
    counts = {t: int((df["colour"] == t).sum()) for t in colours.COLOURS}
    return {
        "name": "xkcd_names",
        "description": "xkcd colour-survey names whose head noun is one of the nine terms",
        "source": {
            "package": "matplotlib",
            "version": matplotlib.__version__,
            "object": "matplotlib.colors.XKCD_COLORS",
            "licence": "CC0 1.0 (stated in matplotlib/_color_data.py)",
            "n_names": len(xkcd_names()),
        },
        "rule": (
            "lower-case; drop text after ' with '; skip blends with '/'; head = last word; "
            "keep if head is a colour term, or a stand-alone -ish form of one (purplish -> purple)"
        ),
        "split": {
            "method": "nao_fusion.data.naming.split: per-colour stratified shuffle",
            "seed": SPLIT_SEED,
            "calibration_fraction": SPLIT_FRACTION,
            "calibration": "rule-base design and tuning",
            "evaluation": "held out; reported agreement only",
        },
        "n_labelled": len(df),
        "counts": counts,
        "outputs": {
            "xkcd_labelled.csv": "sha256:" + hashlib.sha256(canonical_csv(df)).hexdigest(),
        },
    }


def write_manifest(path: str | Path = MANIFEST_PATH) -> Path:
    """(Re)generate the manifest TOML from the data; the checksum is computed, never typed."""
    import tomli_w

    path = Path(path)
    header = (
        "# Generated by nao_fusion.data.naming.write_manifest(); do not edit by hand.\n"
        "# Verify with nao_fusion.data.naming.verify_manifest().\n"
    )
    path.write_text(header + tomli_w.dumps(manifest()), encoding="utf-8")
    return path


def verify_manifest(path: str | Path = MANIFEST_PATH) -> list[str]:
    """Compare the stored manifest with one derived now; return a list of problems (empty = ok)."""
    path = Path(path)
    if not path.is_file():
        return [f"{path}: manifest missing; run nao_fusion.data.naming.write_manifest()"]
    stored = tomllib.loads(path.read_text(encoding="utf-8"))
    now = manifest()
    problems = []
    for key in ("n_labelled", "counts", "outputs", "rule"):
        if stored.get(key) != now[key]:
            problems.append(
                f"{path.name}: {key} differs: stored {stored.get(key)!r}, now {now[key]!r}"
            )
    return problems


# --------------------------------------------------------------------------------------------
# Munsell
# --------------------------------------------------------------------------------------------

_MUNSELL_FAMILIES = ("R", "YR", "Y", "GY", "G", "BG", "B", "PB", "P", "RP")


def munsell_chips(subset: str = "real") -> pd.DataFrame:
    """Munsell renotation chips with sRGB, HSV and Lab, from colour-science (offline).

    Parameters
    ----------
    subset : {"real", "all", "1929"}
        Which table of ``colour.MUNSELL_COLOURS``.

    Returns
    -------
    DataFrame
        ``hue`` (e.g. "5R"), ``family`` (R, YR, …), ``hue_step`` (0–100 around the circle),
        ``value``, ``chroma``, ``x``, ``y``, ``Y`` (xyY, illuminant C, Y in percent),
        ``r``, ``g``, ``b`` (sRGB in [0, 1], clipped), ``in_gamut`` (True when no clipping
        was needed), ``H``, ``S``, ``V`` (degrees, [0, 1]) and ``L``, ``a``, ``b_lab`` (CIE,
        D65) of the clipped sRGB colour.
    """
    import colour

    if subset not in ("real", "all", "1929"):
        raise ValueError(f"subset: expected 'real', 'all' or '1929', got {subset!r}")
    data = colour.MUNSELL_COLOURS[subset]
    spec = [d[0] for d in data]
    xyY = np.array([d[1] for d in data], dtype=np.float64)
    xyY[:, 2] /= 100.0
    xyz = colour.xyY_to_XYZ(xyY)
    illum_c = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["C"]
    rgb = colour.XYZ_to_sRGB(xyz, illuminant=illum_c, chromatic_adaptation_transform="CAT02")
    in_gamut = np.all((rgb >= -1e-3) & (rgb <= 1 + 1e-3), axis=1)
    rgb = np.clip(rgb, 0.0, 1.0)
    hsv = colours.to_hsv(rgb)
    lab = colours.to_lab(rgb)
    hue = [s[0] for s in spec]
    family = [re.sub(r"^[0-9.]+", "", h) for h in hue]
    number = np.array([float(re.match(r"^[0-9.]+", h).group()) for h in hue])
    step = np.array([_MUNSELL_FAMILIES.index(f) for f in family]) * 10.0 + number
    return pd.DataFrame(
        {
            "hue": hue,
            "family": family,
            "hue_step": np.mod(step, 100.0),
            "value": [s[1] for s in spec],
            "chroma": [s[2] for s in spec],
            "x": xyY[:, 0],
            "y": xyY[:, 1],
            "Y": xyY[:, 2] * 100.0,
            "r": rgb[:, 0],
            "g": rgb[:, 1],
            "b": rgb[:, 2],
            "in_gamut": in_gamut,
            "H": hsv[:, 0],
            "S": hsv[:, 1],
            "V": hsv[:, 2],
            "L": lab[:, 0],
            "a": lab[:, 1],
            "b_lab": lab[:, 2],
        }
    )
