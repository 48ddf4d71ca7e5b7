"""Rule bases as data: membership functions and one rule per line, in TOML.

``load("hsv")`` and ``load("lab")`` read the files shipped beside this module;
``load(path)`` reads any file of the same format::

    [system]
    name = "hsv"
    space = "hsv"                      # colour space of the inputs: "hsv" or "lab"

    [[variables]]
    name = "H"
    unit = "degree"
    range = [0, 360]
    circular = true
    terms.red = ["circular_trapezoid", 335, 350, 10, 20]

    [scale]                            # optional; default nao_fusion.core.colours.SCALE
    blue = 1

    [rules]
    lines = [
      "H is orange and S is high and V is low -> brown",
      "H is red and S is mid -> pink (weight 0.5)",
    ]

Thesis: the breakpoints and rules of Tables 2.2, 2.3 and Figs 2.13, 2.14 are not available
(docs/thesis.md §2.4.2–2.4.3); the shipped rule bases are ours, designed and tuned as their file
headers say.
"""

from __future__ import annotations

import math
import tomllib
from importlib import resources
from pathlib import Path

from nao_fusion.core.fuzzy import LinguisticVariable, MembershipFunction, SugenoSystem
from nao_fusion.core.scalars import is_real_number

__all__ = ["available", "load", "loads"]

_DEFAULTS = ("hsv", "lab")
#: Named alternatives shipped beside the defaults: fitted to human naming, breakpoints too
#: (``tools/fit_rulebases.py``, ``nao_fusion.studies.naming_fit``, docs/design.md §4.32).
ALTERNATIVES = ("hsv_fitted", "lab_fitted")
_BUILTIN = _DEFAULTS + ALTERNATIVES


def available() -> tuple[str, ...]:
    """Names of the default rule bases (one per colour space); see also :data:`ALTERNATIVES`."""
    return _DEFAULTS


def load(name_or_path: str | Path) -> SugenoSystem:
    """Load a shipped rule base (``"hsv"``, ``"lab"``, or an alternative such as
    ``"hsv_fitted"``) or a TOML file at a path.

    Raises
    ------
    ValueError
        Unknown name, missing file, or a malformed file (the message names the table, label
        or rule and its line).
    """
    if isinstance(name_or_path, str) and name_or_path in _BUILTIN:
        ref = resources.files(__name__).joinpath(f"{name_or_path}.toml")
        return loads(ref.read_text(encoding="utf-8"), source=f"{name_or_path}.toml")
    if not isinstance(name_or_path, str | Path):
        raise TypeError(
            f"name_or_path: expected one of {_BUILTIN} or a path, got {type(name_or_path).__name__}"
        )
    path = Path(name_or_path)
    if path.suffix != ".toml" and not path.exists():
        raise ValueError(f"name_or_path: expected one of {_BUILTIN} or a .toml path, got {path!s}")
    if not path.is_file():
        raise ValueError(f"name_or_path: no rule-base file at {path!s}")
    return loads(path.read_text(encoding="utf-8"), source=path.name)


def loads(text: str, *, source: str = "<string>") -> SugenoSystem:
    """Build a :class:`~nao_fusion.core.fuzzy.SugenoSystem` from the TOML text of a rule base."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{source}: not valid TOML: {exc}") from None
    system = doc.get("system", {})
    if not isinstance(system, dict):
        raise ValueError(f"{source}: [system] must be a table")
    for key in ("name", "space", "description"):
        if key in system and not isinstance(system[key], str):
            raise ValueError(f"{source}: [system] {key}: expected a string, got {system[key]!r}")
    raw_vars = doc.get("variables")
    if not isinstance(raw_vars, list) or not raw_vars:
        raise ValueError(f"{source}: needs at least one [[variables]] table")
    variables = [_variable(v, k, source) for k, v in enumerate(raw_vars)]
    rules_table = doc.get("rules")
    if not isinstance(rules_table, dict) or not isinstance(rules_table.get("lines"), list):
        raise ValueError(f"{source}: needs a [rules] table with a list 'lines' of rule strings")
    lines = rules_table["lines"]
    scale = doc.get("scale")
    kwargs = {}
    if "period" in system:
        kwargs["period"] = _positive(system["period"], f"{source}: [system] period")
    if scale is not None:
        if not isinstance(scale, dict) or not all(
            is_real_number(v) and math.isfinite(v) for v in scale.values()
        ):
            raise ValueError(f"{source}: [scale] must map colour names to numbers")
        kwargs["scale"] = scale
    return SugenoSystem(
        variables,
        lines,
        name=str(system.get("name", Path(source).stem)),
        space=str(system.get("space", "")),
        source=source,
        line_of_rule=_rule_lines(text, lines),
        **kwargs,
    )


def _positive(value, where: str) -> float:
    """A finite number > 0 (a TOML period), else ``ValueError`` naming ``where``."""
    if not is_real_number(value) or not math.isfinite(value) or value <= 0:
        raise ValueError(f"{where}: expected a finite number > 0, got {value!r}")
    return float(value)


_VARIABLE_KEYS = ("name", "unit", "range", "circular", "period", "terms")


def _variable(raw: dict, k: int, source: str) -> LinguisticVariable:
    where = f"{source}: [[variables]] #{k + 1}"
    if not isinstance(raw, dict) or "name" not in raw:
        raise ValueError(f"{where}: needs a 'name'")
    name = raw["name"]
    if not isinstance(name, str) or not name:
        raise ValueError(f"{where}: name: expected a non-empty string, got {name!r}")
    where = f"{source}: variable {name!r}"
    unknown = sorted(set(raw) - set(_VARIABLE_KEYS))
    if unknown:
        raise ValueError(f"{where}: unknown keys {unknown} (known: {list(_VARIABLE_KEYS)})")
    terms_raw = raw.get("terms")
    if not isinstance(terms_raw, dict) or not terms_raw:
        raise ValueError(f"{where}: needs 'terms.<label> = [kind, breakpoints...]' entries")
    period = _positive(raw.get("period", 360.0), f"{where}: period")
    circular = raw.get("circular", False)
    if not isinstance(circular, bool):
        raise ValueError(f"{where}: circular: expected true or false, got {circular!r}")
    rng = raw.get("range", [0.0, 1.0])
    if (
        not isinstance(rng, list)
        or len(rng) != 2
        or not all(is_real_number(v) and math.isfinite(v) for v in rng)
        or not rng[0] < rng[1]
    ):
        raise ValueError(
            f"{where}: range: expected [low, high], two finite numbers with low < high, got {rng!r}"
        )
    unit = raw.get("unit", "")
    if not isinstance(unit, str):
        raise ValueError(f"{where}: unit: expected a string, got {unit!r}")
    terms = {}
    for label, spec in terms_raw.items():
        if (
            not isinstance(spec, list)
            or len(spec) < 2
            or not isinstance(spec[0], str)
            or not all(is_real_number(v) for v in spec[1:])
        ):
            raise ValueError(
                f"{where}: label {label!r}: expected [kind, breakpoints (numbers)...], got {spec!r}"
            )
        try:
            terms[label] = MembershipFunction(spec[0], tuple(spec[1:]), period)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{where}: label {label!r}: {exc}") from None
    return LinguisticVariable(
        name=name,
        terms=terms,
        unit=unit,
        range=(float(rng[0]), float(rng[1])),
        circular=circular,
    )


def _rule_lines(text: str, rules: list) -> list[int | None]:
    """1-based line of each rule string in the file (searched in order after ``[rules]``)."""
    raw = text.splitlines()
    start = next((i for i, line in enumerate(raw) if line.strip() == "[rules]"), 0)
    out: list[int | None] = []
    pos = start
    for rule in rules:
        found = None
        if isinstance(rule, str):
            for i in range(pos, len(raw)):
                if rule in raw[i]:
                    found = i
                    break
        if found is None:
            out.append(None)
        else:
            out.append(found + 1)
            pos = found + 1
    return out


def fit_consequents(
    variables,
    x,
    truth,
    *,
    min_support: float = 0.5,
    skip=None,
    weights: str = "one",
    balance: bool = True,
    merge_along: str | None = None,
) -> list[str]:
    """Choose a colour for every premise cell by weighted vote on labelled data (Wang–Mendel).

    For every combination of one label per variable (a cell), each labelled sample votes
    for its colour with the cell's firing strength Πⱼ μⱼ(xⱼ); the cell's rule concludes the
    colour with the largest vote. Cells with total vote below ``min_support`` get no rule
    (no rule → y NaN → "no colour" there). This is how the shipped rule bases chose their
    consequents, on the **calibration** split only (Wang & Mendel 1992, "Generating fuzzy
    rules by learning from examples", IEEE SMC 22(6), with fuzzy instead of max votes).

    Parameters
    ----------
    variables : sequence of LinguisticVariable
    x : array_like, shape (N, n_variables)
        Inputs in the variables' units.
    truth : array_like of int, shape (N,)
        Indices into :data:`nao_fusion.core.colours.COLOURS`.
    min_support : float
        Minimum Σ firing for a cell to get a rule.
    skip : callable(dict label-by-variable) -> bool, optional
        Cells to leave without a rule by design (e.g. the achromatic cell S is low).
    weights : {"one", "purity"}
        Rule weight 1, or the share of the winning colour in the cell's vote.
    balance : bool
        Divide each colour's vote by its number of samples (equal prior over the nine
        colours, as for the robot's balls); without it a frequent name (xkcd has 113 blues
        and 6 cyans) wins every shared cell.
    merge_along : str, optional
        Name of a variable whose clause a rule drops when it does not matter: the cells
        that differ only in this variable's label become **one rule without that clause**
        when every one of them that got a rule concludes the same colour and none of them
        is skipped. The merged rule also covers the cells of the group too thinly supported
        for a rule of their own (the evidence around them agrees); its weight (``"purity"``)
        is the winning colour's share of the group's summed vote. On a partition (Σ μ = 1
        over the variable's labels) and with weight 1 the merged rule fires as the sum of
        the rules it replaces, so y is theirs unless the strongest rule, the reference of
        the colour circle's unwrapping, changes. Rule-base simplification by merging rules
        of one consequent (Setnes, Babuška, Kaymak & van Nauta Lemke, IEEE SMC-B 28(3),
        1998); our use: docs/design.md §4.49.

    Returns
    -------
    list of str
        Rule lines such as ``"H is orange and S is high and V is low -> brown"``.
    """
    import itertools

    import numpy as np

    from nao_fusion.core import colours

    if weights not in ("one", "purity"):
        raise ValueError(f"weights: expected 'one' or 'purity', got {weights!r}")
    x = np.asarray(x, dtype=np.float64)
    truth = np.asarray(truth)
    if x.ndim != 2 or x.shape[1] != len(variables):
        raise ValueError(f"x: expected shape (N, {len(variables)}), got {x.shape}")
    if truth.shape != (x.shape[0],):
        raise ValueError(f"truth: expected shape ({x.shape[0]},), got {truth.shape}")
    names = [v.name for v in variables]
    if merge_along is not None and merge_along not in names:
        raise ValueError(f"merge_along: expected one of {names} or None, got {merge_along!r}")
    mus = [v.memberships(x[:, j]) for j, v in enumerate(variables)]
    onehot = np.eye(len(colours.COLOURS))[truth]
    if balance:
        counts = onehot.sum(axis=0)
        onehot = (
            onehot
            / np.where(counts > 0, counts, 1.0)
            * counts.sum()
            / max(int((counts > 0).sum()), 1)
        )
    # every cell: its labels, whether skipped, its vote (None below min_support)
    cells = []
    for combo in itertools.product(*[range(len(v.labels)) for v in variables]):
        labels = {v.name: v.labels[k] for v, k in zip(variables, combo, strict=True)}
        if skip is not None and skip(labels):
            cells.append((labels, True, None))
            continue
        w = np.prod([mus[j][:, k] for j, k in enumerate(combo)], axis=0)
        votes = w @ onehot
        cells.append((labels, False, votes if votes.sum() >= min_support else None))

    def line_of(labels, votes):
        best = int(np.argmax(votes))
        premise = " and ".join(f"{n} is {lab}" for n, lab in labels.items())
        line = f"{premise} -> {colours.COLOURS[best]}"
        if weights == "purity":
            line += f" (weight {votes[best] / votes.sum():.2f})"
        return line

    if merge_along is None:
        return [line_of(labels, votes) for labels, skipped, votes in cells if votes is not None]
    groups: dict[tuple, list] = {}
    for cell in cells:
        rest = tuple((n, lab) for n, lab in cell[0].items() if n != merge_along)
        groups.setdefault(rest, []).append(cell)
    lines = []
    for rest, group in groups.items():  # in the order of each group's first cell
        ruled = [votes for _, skipped, votes in group if votes is not None]
        if not ruled:
            continue
        skipped_any = any(skipped for _, skipped, _ in group)
        if not skipped_any and len({int(np.argmax(v)) for v in ruled}) == 1:
            lines.append(line_of(dict(rest), np.sum(ruled, axis=0)))
        else:
            lines += [line_of(labels, votes) for labels, _, votes in group if votes is not None]
    return lines
