"""Membership functions and a vectorised zero-order Sugeno system on the colour circle.

Thesis §2.3.3 and §2.4 (the Sugeno fuzzy system of the colour detector). What the thesis
says: the inputs H, S, V (or L, a, b) are fuzzified by membership functions, rules conclude
with the colour constants of Table 2.1, and the output y is numeric (docs/thesis.md §2.1–2.3,
§2.4.3). What it does not say (thesis: not available) and we chose (docs/design.md §4.2–4.3):

* zero order, **product** t-norm for "and" (the thesis's piecewise-multilinear argument points
  to it), rule weights multiply the firing strength (MATLAB's convention; see the note on
  simpful below);
* the output is the weighted average of the rule constants **unwrapped on the colour
  circle**: the scale 1…9 is a circle (Cyan 9 is next to Blue 1), so each constant is shifted
  by a multiple of 9 to lie within ±4.5 of the constant of the strongest rule, averaged, and
  wrapped back into [0.5, 9.5). Away from the Cyan–Blue seam this *is* the textbook
  Σ wᵢzᵢ / Σ wᵢ; across the seam y stays between the colours that fired instead of landing on
  Brown (the "special case" of thesis §2.4.4, Fig. 2.15);
* when no rule fires (Σ wᵢ = 0, e.g. an achromatic pixel) y is NaN, meaning "no colour" —
  never a silent 0 (simpful returns 0 and prints a warning).

Membership functions are trapezoids, triangles and circular trapezoids (hue wraps at 360°),
all vectorised over arrays of any shape. :func:`colour_map` labels a uint8 frame exactly by
a lookup in the system's table of all 2²⁴ colours (:mod:`nao_fusion.core.colour_table`,
docs/design.md §4.31), or approximately through :class:`ColourLUT`, a table of the quantised
cube (``benchmarks/bench_colour.py`` times both); rule bases are data files read by
:mod:`nao_fusion.core.rulebases`.

Note on simpful 2.12's rule weights: its Sugeno output is Σ wᵢ·weightᵢ·zᵢ / Σ wᵢ (the weight
scales the constant, not the firing strength; ``simpful.py`` ``mediate``). Our weights enter
numerator and denominator, so a rule of weight 2 is the same rule written twice.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from nao_fusion.core import colours
from nao_fusion.core.scalars import is_real_number, is_whole_number

__all__ = [
    "ColourLUT",
    "LinguisticVariable",
    "MembershipFunction",
    "Rule",
    "SugenoSystem",
    "circular_trapezoid",
    "colour_map",
    "parse_rule",
    "to_simpful",
    "trapezoid",
    "triangle",
]

MF_KINDS = ("trapezoid", "triangle", "circular_trapezoid")


# --------------------------------------------------------------------------------------------
# membership functions
# --------------------------------------------------------------------------------------------


def _check_params(kind: str, params: Sequence[float]) -> tuple[float, ...]:
    n = 3 if kind == "triangle" else 4
    try:
        p = tuple(float(v) for v in params)
    except (TypeError, ValueError):
        raise TypeError(f"{kind}: expected {n} numbers, got {params!r}") from None
    if len(p) != n:
        raise ValueError(f"{kind}: expected {n} breakpoints, got {len(p)}: {p}")
    if any(math.isnan(v) for v in p):
        raise ValueError(f"{kind}: breakpoints must not be NaN, got {p}")
    if kind == "circular_trapezoid":
        if not all(math.isfinite(v) for v in p):
            raise ValueError(f"circular_trapezoid: breakpoints must be finite, got {p}")
        return p
    if list(p) != sorted(p):
        raise ValueError(f"{kind}: breakpoints must be non-decreasing, got {p}")
    a, b = p[0], p[1]
    c, d = p[-2], p[-1]
    if math.isinf(a) and not math.isinf(b):
        raise ValueError(f"{kind}: an open left shoulder needs a = b = -inf, got {p}")
    if math.isinf(d) and not math.isinf(c):
        raise ValueError(f"{kind}: an open right shoulder needs c = d = +inf, got {p}")
    if a == d:
        raise ValueError(f"{kind}: support must have positive length, got {p}")
    return p


def trapezoid(x, a: float, b: float, c: float, d: float) -> np.ndarray:
    """Trapezoidal membership: 0 below a, rising to 1 on [b, c], falling to 0 at d.

    Parameters
    ----------
    x : array_like
        Input values (any shape), in the unit of the variable.
    a, b, c, d : float
        Breakpoints, a ≤ b ≤ c ≤ d. ``a == b`` is a vertical left edge (μ(b) = 1);
        ``a = b = -inf`` an open left shoulder; likewise ``c = d = +inf`` on the right.

    Returns
    -------
    ndarray of float64, same shape as ``x``, values in [0, 1].
    """
    return MembershipFunction("trapezoid", (a, b, c, d))(x)


def _trapezoid(x: np.ndarray, a: float, b: float, c: float, d: float) -> np.ndarray:
    with np.errstate(invalid="ignore", divide="ignore"):
        left = np.where(x >= b, 1.0, np.where(x <= a, 0.0, (x - a) / (b - a)))
        right = np.where(x <= c, 1.0, np.where(x >= d, 0.0, (d - x) / (d - c)))
    return np.minimum(left, right)


def triangle(x, a: float, b: float, c: float) -> np.ndarray:
    """Triangular membership with feet a, c and peak b (a ≤ b ≤ c); see :func:`trapezoid`."""
    return MembershipFunction("triangle", (a, b, c))(x)


def circular_trapezoid(x, a: float, b: float, c: float, d: float, period: float = 360.0):
    """Trapezoid on a circle (hue in degrees wraps at 360°).

    The breakpoints are visited in increasing angle *around the circle* starting at ``a``:
    ``(335, 350, 10, 20)`` is red, rising from 335° to 350°, 1 up to 10°, 0 again at 20°.

    Parameters
    ----------
    x : array_like
        Angles (any real value; taken modulo ``period``).
    a, b, c, d : float
        Breakpoints in the unit of ``x``; the arcs a→b→c→d must total less than one turn.
    period : float
        Length of the circle (360 for degrees).

    Returns
    -------
    ndarray of float64, same shape as ``x``.
    """
    return MembershipFunction("circular_trapezoid", (a, b, c, d), period)(x)


def _circular_offsets(a, b, c, d, period):
    ob = (b - a) % period
    oc = ob + (c - b) % period
    od = oc + (d - c) % period
    return ob, oc, od


def _circular_trapezoid(x, a, b, c, d, period):
    ob, oc, od = _circular_offsets(a, b, c, d, period)
    u = np.mod(x - a, period)
    return _trapezoid(u, 0.0, ob, oc, od)


@dataclass(frozen=True)
class MembershipFunction:
    """A named shape with its breakpoints: ``MembershipFunction("trapezoid", (0, 0, .2, .3))``.

    ``kind`` is one of ``"trapezoid"``, ``"triangle"``, ``"circular_trapezoid"``; ``period``
    only matters for the circular kind. Calling it evaluates the membership on an array.
    """

    kind: str
    params: tuple[float, ...]
    period: float = 360.0

    def __post_init__(self):
        if self.kind not in MF_KINDS:
            raise ValueError(f"kind: expected one of {MF_KINDS}, got {self.kind!r}")
        object.__setattr__(self, "params", _check_params(self.kind, self.params))
        if self.kind == "circular_trapezoid":
            if not (is_real_number(self.period) and self.period > 0 and math.isfinite(self.period)):
                raise ValueError(f"period: expected a positive number, got {self.period!r}")
            od = _circular_offsets(*self.params, self.period)[2]
            if od <= 0 or od >= self.period:
                raise ValueError(
                    f"circular_trapezoid: breakpoints {self.params} must span more than 0 "
                    f"and less than one turn ({self.period}), got {od}"
                )

    def __call__(self, x) -> np.ndarray:
        arr = np.asarray(x)
        if not (np.issubdtype(arr.dtype, np.integer) or np.issubdtype(arr.dtype, np.floating)):
            # np.asarray(None, float) would be NaN: a missing input must not pass as "no colour"
            raise TypeError(f"x: expected numbers, got {type(x).__name__} (dtype {arr.dtype})")
        x = arr.astype(np.float64, copy=False)
        if self.kind == "triangle":
            a, b, c = self.params
            return _trapezoid(x, a, b, b, c)
        if self.kind == "trapezoid":
            return _trapezoid(x, *self.params)
        return _circular_trapezoid(x, *self.params, self.period)

    def plain_trapezoids(self, big: float = 1e6) -> list[tuple[str, tuple[float, ...]]]:
        """This function as plain trapezoids (a, b, c, d), for peers without circular ones.

        Infinite shoulders become ±``big``; a triangle is the trapezoid (a, b, b, c). A
        circular trapezoid is unrolled from a; when it crosses the period it becomes two
        trapezoids, suffixes ``"xa"`` and ``"xb"`` (the second shifted by −period), whose
        maximum is the circular membership (they do not overlap). Used by :func:`to_simpful`
        and the pyfuzzylite export of ``benchmarks/bench_colour.py``.

        Returns
        -------
        list of (suffix, (a, b, c, d))
            ``[("", p)]``, or ``[("xa", p), ("xb", p − period)]`` for a split function.
        """
        p = [big if v == np.inf else -big if v == -np.inf else v for v in self.params]
        if self.kind == "triangle":
            return [("", (p[0], p[1], p[1], p[2]))]
        if self.kind == "trapezoid":
            return [("", tuple(p))]
        a, period = p[0], self.period
        p = [a, *(a + ((v - a) % period) for v in p[1:])]
        if p[3] > period:
            return [("xa", tuple(p)), ("xb", tuple(v - period for v in p))]
        return [("", tuple(p))]

    def core(self) -> tuple[float, float]:
        """The plateau [b, c] where μ = 1 (peak twice for a triangle)."""
        p = self.params
        return (p[1], p[1]) if self.kind == "triangle" else (p[1], p[2])


@dataclass(frozen=True)
class LinguisticVariable:
    """An input variable (e.g. H) with its unit, range and linguistic labels.

    Parameters
    ----------
    name : str
        Name used in rules ("H").
    terms : mapping label -> MembershipFunction
        Ordered labels ("red", "orange", ...).
    unit : str
        Unit, for documentation and plots ("degree").
    range : (float, float)
        Domain for plotting and random tests; not a clip.
    circular : bool
        True for hue; the terms should then be circular trapezoids.
    """

    name: str
    terms: Mapping[str, MembershipFunction]
    unit: str = ""
    range: tuple[float, float] = (0.0, 1.0)
    circular: bool = False

    def __post_init__(self):
        if not self.terms:
            raise ValueError(f"variable {self.name!r}: needs at least one label")
        object.__setattr__(self, "terms", dict(self.terms))

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(self.terms)

    def memberships(self, x) -> np.ndarray:
        """μ of every label: (..., T) for x of shape (...)."""
        x = np.asarray(x, dtype=np.float64)
        return np.stack([mf(x) for mf in self.terms.values()], axis=-1)


# --------------------------------------------------------------------------------------------
# rules
# --------------------------------------------------------------------------------------------

_RULE_RE = re.compile(
    r"^\s*(?:if\s+)?(?P<premise>.+?)\s*(?:->|→|\bthen\b)\s*(?P<colour>[A-Za-z_][\w-]*)"
    r"\s*(?:\(\s*weight\s*(?:=|:)?\s*(?P<weight>[-+0-9.eE]+)\s*\))?\s*$",
    re.IGNORECASE,
)
_CLAUSE_RE = re.compile(r"^\s*(?P<var>[A-Za-z_]\w*)\s+is\s+(?P<label>[A-Za-z_][\w-]*)\s*$")


@dataclass(frozen=True)
class Rule:
    """One rule: ``premise`` = ((variable, label), ...) joined by "and"; ``colour``; ``weight``."""

    premise: tuple[tuple[str, str], ...]
    colour: str
    weight: float = 1.0
    text: str = ""

    def __str__(self) -> str:
        if self.text:
            return self.text
        lhs = " and ".join(f"{v} is {lab}" for v, lab in self.premise)
        w = "" if self.weight == 1.0 else f" (weight {self.weight:g})"
        return f"{lhs} -> {self.colour}{w}"


def parse_rule(text: str, *, where: str = "rule") -> Rule:
    """Parse ``"H is orange and S is high and V is low -> brown"`` (optional ``(weight 0.5)``).

    ``where`` names the rule in error messages (e.g. ``"rule 7 (line 88 of hsv.toml)"``).

    Raises
    ------
    ValueError
        Malformed rule (no ``->``, clause not of the form "X is label", bad weight).
    """
    if not isinstance(text, str):
        raise TypeError(f"{where}: expected a rule string, got {type(text).__name__}")
    m = _RULE_RE.match(text)
    if not m:
        raise ValueError(
            f"{where}: cannot parse {text!r}; expected 'X is label and Y is label -> colour'"
        )
    clauses = re.split(r"\s+and\s+", m.group("premise"), flags=re.IGNORECASE)
    premise = []
    for clause in clauses:
        cm = _CLAUSE_RE.match(clause)
        if not cm:
            raise ValueError(f"{where}: cannot parse clause {clause!r} in {text!r}")
        premise.append((cm.group("var"), cm.group("label")))
    names = [v for v, _ in premise]
    if len(set(names)) != len(names):
        raise ValueError(f"{where}: a variable appears twice in {text!r}")
    weight = 1.0
    if m.group("weight") is not None:
        try:
            weight = float(m.group("weight"))
        except ValueError:
            raise ValueError(f"{where}: bad weight {m.group('weight')!r} in {text!r}") from None
        if not (math.isfinite(weight) and weight >= 0):
            raise ValueError(f"{where}: weight must be finite and ≥ 0, got {weight}")
    return Rule(tuple(premise), m.group("colour").lower(), weight, text.strip())


# --------------------------------------------------------------------------------------------
# the Sugeno system
# --------------------------------------------------------------------------------------------


@dataclass
class SugenoSystem:
    """Zero-order Sugeno system whose rule constants live on the colour circle.

    Parameters
    ----------
    variables : sequence of LinguisticVariable
        The inputs, in the order of the last axis of ``x`` (H, S, V or L, a, b).
    rules : sequence of Rule or str
        Rules; strings are parsed with :func:`parse_rule`.
    scale : mapping colour -> constant
        Rule constants (default :data:`nao_fusion.core.colours.SCALE`, Blue 1 … Cyan 9).
    period : float
        Length of the scale circle (default 9: Cyan is next to Blue).
    name, space : str
        Name of the system and the colour space of its inputs (``"hsv"``/``"lab"``).
    source : str
        Where it came from (file path), used in error messages.

    Notes
    -----
    Firing strength of rule i: wᵢ = weightᵢ · Πⱼ μ_{ij}(xⱼ) (product t-norm). Output (docs/design.md
    §4.2): let r be the rule with the largest wᵢ; z̃ᵢ = zᵢ + 9·round((z_r − zᵢ)/9);
    y = wrap(Σ wᵢz̃ᵢ / Σ wᵢ) into [0.5, 9.5); y = NaN when Σ wᵢ = 0.
    """

    variables: Sequence[LinguisticVariable]
    rules: Sequence[Rule | str]
    scale: Mapping[str, float] = field(default_factory=lambda: dict(colours.SCALE))
    period: float = float(colours.SCALE_PERIOD)
    name: str = "sugeno"
    space: str = ""
    source: str = ""
    line_of_rule: Sequence[int | None] = ()

    def __post_init__(self):
        self.variables = tuple(self.variables)
        if not self.variables:
            raise ValueError("variables: need at least one input variable")
        names = [v.name for v in self.variables]
        if len(set(names)) != len(names):
            raise ValueError(f"variables: duplicate names in {names}")
        self.scale = {str(k).lower(): float(v) for k, v in dict(self.scale).items()}
        if not (is_real_number(self.period) and math.isfinite(self.period) and self.period > 0):
            raise ValueError(f"period: expected a finite number > 0, got {self.period!r}")
        self.period = float(self.period)
        lines = list(self.line_of_rule) + [None] * (len(self.rules) - len(self.line_of_rule))
        self.line_of_rule = tuple(lines[: len(self.rules)])
        parsed = []
        for i, rule in enumerate(self.rules):
            where = self._where(i)
            r = parse_rule(rule, where=where) if isinstance(rule, str) else rule
            if not isinstance(r, Rule):
                raise TypeError(f"{where}: expected a Rule or a string, got {type(r).__name__}")
            for var, label in r.premise:
                if var not in names:
                    raise ValueError(
                        f"{where}: unknown variable {var!r} in {str(r)!r} (known: {names})"
                    )
                labels = self.variables[names.index(var)].labels
                if label not in labels:
                    raise ValueError(
                        f"{where}: unknown label {label!r} for variable {var!r} in {str(r)!r} "
                        f"(known: {list(labels)})"
                    )
            if r.colour not in self.scale:
                raise ValueError(
                    f"{where}: unknown colour {r.colour!r} in {str(r)!r} "
                    f"(known: {list(self.scale)})"
                )
            parsed.append(r)
        if not parsed:
            raise ValueError("rules: need at least one rule")
        self.rules = tuple(parsed)
        # index arrays: term index per (rule, variable), -1 = variable not in the premise
        terms = np.full((len(parsed), len(names)), -1, dtype=np.intp)
        for i, r in enumerate(parsed):
            for var, label in r.premise:
                j = names.index(var)
                terms[i, j] = self.variables[j].labels.index(label)
        self._terms = terms
        self._constants = np.array([self.scale[r.colour] for r in parsed], dtype=np.float64)
        self._weights = np.array([r.weight for r in parsed], dtype=np.float64)
        self._plan = _BlockPlan(self)

    def _where(self, i: int) -> str:
        line = self.line_of_rule[i] if i < len(self.line_of_rule) else None
        if line is not None and self.source:
            return f"rule {i + 1} (line {line} of {self.source})"
        if self.source:
            return f"rule {i + 1} of {self.source}"
        return f"rule {i + 1}"

    # ---------------------------------------------------------------- introspection
    @property
    def n_inputs(self) -> int:
        return len(self.variables)

    @property
    def input_names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.variables)

    @property
    def constants(self) -> np.ndarray:
        """Rule constants zᵢ, shape (R,)."""
        return self._constants.copy()

    @property
    def weights(self) -> np.ndarray:
        """Rule weights, shape (R,)."""
        return self._weights.copy()

    def variable(self, name: str) -> LinguisticVariable:
        for v in self.variables:
            if v.name == name:
                return v
        raise ValueError(f"name: expected one of {self.input_names}, got {name!r}")

    def with_rules(self, rules: Sequence[Rule | str]) -> SugenoSystem:
        """A copy with a different rule list (same variables, scale and period)."""
        return SugenoSystem(
            self.variables, list(rules), self.scale, self.period, self.name, self.space
        )

    def rule_table(self) -> pd.DataFrame:
        """One row per rule: its premise labels per variable ("" = any), colour, constant, weight."""
        rows = []
        for i, r in enumerate(self.rules):
            row = {"rule": i + 1}
            prem = dict(r.premise)
            for v in self.input_names:
                row[v] = prem.get(v, "")
            row.update(colour=r.colour, constant=self.scale[r.colour], weight=r.weight)
            rows.append(row)
        return pd.DataFrame(rows)

    # ---------------------------------------------------------------- evaluation
    def _prepare(self, x) -> np.ndarray:
        arr = np.asarray(x)
        if arr.dtype == object or not (
            np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)
        ):
            raise TypeError(f"x: expected a numeric array, got dtype {arr.dtype}")
        arr = arr.astype(np.float64, copy=False)
        if arr.ndim == 0 or arr.shape[-1] != self.n_inputs:
            raise ValueError(
                f"x: expected shape (..., {self.n_inputs}) with inputs {self.input_names}, "
                f"got shape {arr.shape}"
            )
        if not np.all(np.isfinite(arr)):
            raise ValueError("x: contains NaN or infinite values")
        return arr

    def firing_strengths(self, x) -> np.ndarray:
        """Weighted firing strengths wᵢ = weightᵢ · Πⱼ μ_{ij}(xⱼ), shape (..., R).

        Parameters
        ----------
        x : array_like, shape (..., n_inputs)
            Inputs in the units of the variables (H degrees, S and V in [0, 1]; or L*, a*, b*).
        """
        arr = self._prepare(x)
        return self._firing(arr)

    def _firing(self, arr: np.ndarray) -> np.ndarray:
        w = np.broadcast_to(self._weights, (*arr.shape[:-1], len(self.rules))).copy()
        for j, var in enumerate(self.variables):
            idx = self._terms[:, j]
            used = idx >= 0
            if not used.any():
                continue
            mu = var.memberships(arr[..., j])  # (..., T)
            w[..., used] *= mu[..., idx[used]]
        return w

    def _aggregate(self, w: np.ndarray) -> np.ndarray:
        z = self._constants
        total = w.sum(axis=-1)
        ref = z[np.argmax(w, axis=-1)]  # constant of the strongest rule, (...)
        shift = np.round((ref[..., None] - z) / self.period) * self.period
        z_unwrapped = z + shift  # (..., R), within ±period/2 of ref
        with np.errstate(invalid="ignore", divide="ignore"):
            y = (w * z_unwrapped).sum(axis=-1) / total
        lo = self._wrap_low()
        y = np.mod(y - lo, self.period) + lo
        return np.where(total > 0, y, np.nan)

    def _wrap_low(self) -> float:
        return float(min(self.scale.values())) - 0.5

    def evaluate(self, x) -> np.ndarray:
        """Sugeno output y, shape (...) for x of shape (..., n_inputs).

        Returns
        -------
        ndarray of float64
            y in [0.5, 9.5) on the colour scale (Blue 1 … Cyan 9); NaN where no rule fires
            ("no colour"; :func:`nao_fusion.core.threshold.decide` maps it to the no-colour code).

        Notes
        -----
        Evaluated in blocks of :attr:`BLOCK` inputs. The inputs are first sorted by the cell
        of the grid of all breakpoints they fall in (between two consecutive breakpoints of
        every variable the set of non-zero labels does not change), so that a block holds
        inputs of few cells. In each block, a membership function is computed only if the
        block's range of its variable meets its support, and a rule only if all its premise
        labels can be non-zero there: a block fires a handful of the rules. The firing
        strengths are the definition's, bit for bit, and the sums over the rules that can fire
        are added in the order numpy adds a sum over all rules (:func:`_pairwise_sum`), so y
        is, bit for bit, the dense formula's (:meth:`firing_strengths` then the weighted
        average over every rule), whatever the block, its size or the order of the inputs
        (tested, ``tests/test_fuzzy.py``); against the definition evaluated rule by rule in
        another order (``tests/_fuzzy_reference.py``) it differs by rounding (≤ 1e-12).
        """
        arr = self._prepare(x)
        flat = arr.reshape(-1, self.n_inputs)
        n, step = flat.shape[0], self.BLOCK
        xt = np.ascontiguousarray(flat.T)  # (n_inputs, N): one contiguous row per variable
        order = self._plan.cell_order(xt) if n > 2 * step else None
        if order is not None:  # inputs of one cell side by side
            xt = np.take(xt, order, axis=1)
        y = np.empty(n, dtype=np.float64)
        for start in range(0, n, step):
            y[start : start + step] = self._plan.evaluate_block(xt[:, start : start + step])
        if order is not None:
            out = np.empty_like(y)
            out[order] = y
            y = out
        return y.reshape(arr.shape[:-1])

    __call__ = evaluate

    #: inputs per block in :meth:`evaluate` (speed only: y does not depend on it)
    BLOCK = 4096

    def explain(self, sample) -> pd.DataFrame:
        """The rules that fired for one input vector, strongest first.

        Parameters
        ----------
        sample : array_like, shape (n_inputs,)

        Returns
        -------
        DataFrame
            Columns: ``rule`` (1-based), ``text``, ``colour``, ``constant``, ``unwrapped``
            (constant after unwrapping on the circle), one column ``mu_<var>`` per variable
            (membership of the rule's label; 1 when the variable is not in the premise),
            ``weight``, ``strength`` (wᵢ) and ``share`` (wᵢ/Σw). ``df.attrs["y"]`` holds y.
        """
        arr = self._prepare(sample)
        if arr.shape != (self.n_inputs,):
            raise ValueError(
                f"sample: expected one input vector of shape ({self.n_inputs},), got {arr.shape}"
            )
        w = self._firing(arr)
        y = float(self._aggregate(w))
        fired = np.flatnonzero(w > 0)
        order = fired[np.argsort(-w[fired], kind="stable")]
        z = self._constants
        ref = z[np.argmax(w)] if fired.size else np.nan
        rows = []
        for i in order:
            row = {
                "rule": int(i + 1),
                "text": str(self.rules[i]),
                "colour": self.rules[i].colour,
                "constant": z[i],
                "unwrapped": z[i] + np.round((ref - z[i]) / self.period) * self.period,
            }
            for j, var in enumerate(self.variables):
                t = self._terms[i, j]
                row[f"mu_{var.name}"] = 1.0 if t < 0 else float(var.memberships(arr[j])[t])
            row.update(weight=self._weights[i], strength=w[i], share=w[i] / w.sum())
            rows.append(row)
        cols = ["rule", "text", "colour", "constant", "unwrapped"]
        cols += [f"mu_{v}" for v in self.input_names] + ["weight", "strength", "share"]
        df = pd.DataFrame(rows, columns=cols)
        df.attrs["y"] = y
        return df

    # ---------------------------------------------------------------- images
    def inputs_from_rgb(self, image, *, order: str = "rgb") -> np.ndarray:
        """Convert an sRGB image (uint8 or float in [0, 1], (..., 3)) to this system's inputs."""
        if self.space == "hsv":
            return colours.to_hsv(image, order=order)
        if self.space == "lab":
            return colours.to_lab(image, order=order)
        raise ValueError(
            f"space: this system's colour space must be 'hsv' or 'lab' to read RGB, got "
            f"{self.space!r}"
        )

    def evaluate_rgb(self, image, *, order: str = "rgb") -> np.ndarray:
        """y for every pixel of an sRGB image (direct evaluation, no lookup table)."""
        return self.evaluate(self.inputs_from_rgb(image, order=order))


class _BlockPlan:
    """The arrays :meth:`SugenoSystem.evaluate` needs, prepared once per system.

    Every membership function becomes a row (a, b − a, d, d − c) of a trapezoid on u, where
    u = x for a plain trapezoid and u = (x − a₀) mod period for a circular one (then
    a = 0); open shoulders become a = −inf or d = +inf with a unit slope denominator, so
    that min((u − a)/(b − a), (d − u)/(d − c)) clipped to [0, 1] is, bit for bit, the
    membership of :func:`trapezoid` (its divisions are the same; x ≥ b gives a ratio ≥ 1
    because rounding is monotone). Vertical edges (a = b or c = d finite) are rows apart.
    """

    def __init__(self, system: SugenoSystem):
        self.period = float(system.period)
        self.low = system._wrap_low()
        self.weights = system._weights
        z = system._constants
        # unwrapped[i, r]: rule i's constant when rule r is the strongest (docs/design.md §4.2)
        self.unwrapped = z[:, None] + np.round((z[None, :] - z[:, None]) / self.period) * (
            self.period
        )
        self.vars = []
        for j, var in enumerate(system.variables):
            rows = []
            for mf in var.terms.values():
                p = mf.params
                if mf.kind == "triangle":
                    p = (p[0], p[1], p[1], p[2])
                shift = None
                if mf.kind == "circular_trapezoid":
                    shift, period = p[0], mf.period
                    ob, oc, od = _circular_offsets(*p, period)
                    p = (0.0, ob, oc, od)
                else:
                    period = math.inf
                rows.append((shift, period, *p))
            self.vars.append(_VariablePlan(rows, system._terms[:, j]))

    def cell_order(self, xt: np.ndarray) -> np.ndarray:
        """A permutation of the inputs xt (n_inputs, N) that groups them by breakpoint cell.

        The cell of x along a variable is looked up on a fine uniform grid (a grid step that
        straddles a breakpoint goes to one side: the order only changes speed, not y).
        """
        key = np.zeros(xt.shape[1], dtype=np.int64)
        for vp, x in zip(self.vars, xt, strict=True):
            key *= vp.n_cells
            key += vp.cell_of(x)
        if int(np.prod([vp.n_cells for vp in self.vars])) <= np.iinfo(np.uint16).max:
            key = key.astype(np.uint16)  # numpy radix-sorts 16-bit keys
        return np.argsort(key, kind="stable")

    def evaluate_block(self, xt: np.ndarray) -> np.ndarray:
        """y of a block of inputs, xt of shape (n_inputs, B) (one row per variable)."""
        n = xt.shape[1]
        possible = np.ones(len(self.weights), dtype=bool)
        for vp, x in zip(self.vars, xt, strict=True):
            possible &= vp.rules_possible(x)
        rules = np.flatnonzero(possible)
        out = np.full(n, np.nan)
        if rules.size == 0 or n == 0:
            return out
        w = np.empty((rules.size, n))
        w[:] = self.weights[rules, None]
        for vp, x in zip(self.vars, xt, strict=True):  # variable order, as the definition
            vp.multiply(w, x, rules)
        if rules.size == 1:  # one rule: the same arithmetic, without the loops
            fired = w[0] > 0
            wf = w[0][fired]
            y = (wf * self.unwrapped[rules[0], rules[0]]) / wf
            out[fired] = np.mod(y - self.low, self.period) + self.low
            return out
        strongest = np.zeros(n, dtype=np.intp)  # first rule of largest strength, in rule order
        best = w[0].copy()
        for k in range(1, rules.size):
            stronger = w[k] > best
            np.copyto(best, w[k], where=stronger)
            strongest[stronger] = k
        unwrapped = self.unwrapped[np.ix_(rules, rules)]  # [k, m]: rule k's, rule m strongest
        n_rules = len(self.weights)
        total = _pairwise_sum(list(w), rules, n_rules)
        num = _pairwise_sum(
            [w[k] * unwrapped[k, strongest] for k in range(rules.size)], rules, n_rules
        )
        fired = total > 0
        with np.errstate(invalid="ignore", divide="ignore"):
            y = num / total
        y = np.mod(y - self.low, self.period) + self.low
        out[fired] = y[fired]
        return out


def _pairwise_sum(rows: list, positions: np.ndarray, n: int, start: int = 0):
    """Σ of a length-n vector that is ``rows[k]`` at ``positions[k]`` and 0 elsewhere.

    Added in numpy's own order for ``ndarray.sum`` over a contiguous axis (pairwise: fewer
    than 8 terms one after the other from −0.0; up to 128 in 8 interleaved partial sums
    combined as ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7)), the rest after; more
    split in halves of a multiple of 8), so that the sum over the rules that can fire is,
    bit for bit, the sum over all rules: the others add exact zeros. Rule order, block size
    and the other inputs of a block therefore never change y (``tests/test_fuzzy.py`` checks
    this against ``ndarray.sum``).
    """
    if n < 8:
        total = -0.0
        for row in rows:
            total = total + row
        return total
    if n <= 128:
        part = [0.0] * 8
        last = start + n - n % 8
        rest = []
        for row, p in zip(rows, positions, strict=True):
            if p < last:
                k = (p - start) % 8
                part[k] = part[k] + row
            else:
                rest.append(row)
        total = ((part[0] + part[1]) + (part[2] + part[3])) + (
            (part[4] + part[5]) + (part[6] + part[7])
        )
        for row in rest:
            total = total + row
        return total
    half = n // 2
    half -= half % 8
    low = positions < start + half
    rows_low = [r for r, keep in zip(rows, low, strict=True) if keep]
    rows_high = [r for r, keep in zip(rows, low, strict=True) if not keep]
    return _pairwise_sum(rows_low, positions[low], half, start) + _pairwise_sum(
        rows_high, positions[~low], n - half, start + half
    )


class _VariablePlan:
    """The membership rows of one variable and which rules use which label (-1: not used)."""

    def __init__(self, rows, term_of_rule: np.ndarray):
        arr = np.array([r[1:] for r in rows], dtype=np.float64)  # period, a, b, c, d
        self.shift = np.array([0.0 if r[0] is None else r[0] for r in rows])
        self.circular = np.array([r[0] is not None for r in rows])
        self.period = arr[:, 0]
        a, b, c, d = arr[:, 1], arr[:, 2], arr[:, 3], arr[:, 4]
        self.a, self.b, self.c, self.d = a, b, c, d
        self.left_step = np.isfinite(a) & (a == b)  # vertical left edge: μ(b) = 1
        self.right_step = np.isfinite(d) & (c == d)
        with np.errstate(invalid="ignore"):
            self.ba = np.where(np.isfinite(a) & (b > a), b - a, 1.0)
            self.dc = np.where(np.isfinite(d) & (d > c), d - c, 1.0)
        points = [np.r_[a, b, c, d]]
        if self.circular.any():
            cp = self.period[self.circular]
            sh = self.shift[self.circular]
            for col in (a, b, c, d):
                points.append(np.mod(sh + col[self.circular], cp))
        pts = np.concatenate(points)
        breaks = np.unique(pts[np.isfinite(pts)])
        self.n_cells = breaks.size + 1
        lo, hi = (breaks[0], breaks[-1]) if breaks.size else (0.0, 1.0)
        span = max(hi - lo, 1e-12)
        self._grid = (lo - span / 64, (self._GRID - 1) / (span * (1 + 2 / 64)))
        centres = self._grid[0] + (np.arange(self._GRID) + 0.5) / self._grid[1]
        self._cell_of_grid = np.searchsorted(breaks, centres).astype(np.intp)
        self.term_of_rule = term_of_rule
        self.n_terms = len(rows)
        self.used = term_of_rule >= 0

    _GRID = 4096

    def cell_of(self, x: np.ndarray) -> np.ndarray:
        """Breakpoint cell of each x (approximately: see :meth:`_BlockPlan.cell_order`)."""
        g = x - self._grid[0]
        g *= self._grid[1]
        np.clip(g, 0, self._GRID - 1, out=g)
        return self._cell_of_grid[g.astype(np.intp)]

    def terms_possible(self, x: np.ndarray) -> np.ndarray:
        """Labels whose membership can be > 0 somewhere in x (conservative: never a false no)."""
        lo, hi = float(x.min()), float(x.max())
        out = (hi >= self.a) & (lo <= self.d)
        if self.circular.any():
            p = self.period
            margin = 1e-9 * np.where(np.isfinite(p), p, 1.0)
            with np.errstate(invalid="ignore"):
                ulo = np.mod(lo - self.shift, p)
                arc = (ulo <= self.d + margin) | (ulo + (hi - lo) >= p - margin) | (hi - lo >= p)
            out = np.where(self.circular, arc, out)
        return out

    def rules_possible(self, x: np.ndarray) -> np.ndarray:
        possible = self.terms_possible(x)
        return ~self.used | possible[np.maximum(self.term_of_rule, 0)]

    def memberships(self, x: np.ndarray, terms: np.ndarray) -> np.ndarray:
        """μ of the given labels, shape (len(terms), B), bit for bit :func:`trapezoid`'s."""
        circ = self.circular[terms]
        if circ.any():
            u = np.empty((terms.size, x.size))
            u[~circ] = x
            c = terms[circ]
            u[circ] = np.mod(x[None, :] - self.shift[c, None], self.period[c, None])
        else:
            u = np.broadcast_to(x, (terms.size, x.size))
        left = u - self.a[terms, None]
        left /= self.ba[terms, None]
        right = self.d[terms, None] - u
        right /= self.dc[terms, None]
        for k in np.flatnonzero(self.left_step[terms]):
            left[k] = np.where(u[k] >= self.b[terms[k]], np.inf, -np.inf)
        for k in np.flatnonzero(self.right_step[terms]):
            right[k] = np.where(u[k] <= self.c[terms[k]], np.inf, -np.inf)
        np.minimum(left, right, out=left)
        return np.clip(left, 0.0, 1.0, out=left)

    def multiply(self, w: np.ndarray, x: np.ndarray, rules: np.ndarray) -> None:
        """w *= μ of each rule's label of this variable (rules that do not use it: untouched)."""
        t = self.term_of_rule[rules]
        used = t >= 0
        if not used.any():
            return
        needed = np.zeros(self.n_terms, dtype=bool)
        needed[t[used]] = True
        terms = np.flatnonzero(needed)
        row = np.cumsum(needed) - 1  # label -> its row in mu
        mu = self.memberships(x, terms)
        if used.all():
            w *= mu[row[t]]
        else:
            w[used] *= mu[row[t[used]]]


# --------------------------------------------------------------------------------------------
# fast per-pixel colour map
# --------------------------------------------------------------------------------------------


class ColourLUT:
    """Lookup table of a Sugeno system over the quantised uint8 RGB cube.

    Each channel is quantised to ``bits`` bits (cells of 2^(8−bits) grey levels); the system
    is evaluated once at the centre of every cell (converted with :mod:`nao_fusion.core.colours`
    to the system's HSV or Lab units), and a frame is mapped by one gather. Agreement with
    direct evaluation: exact at cell centres; elsewhere within the change of y across one
    cell (tested in ``tests/test_fuzzy.py``). Our choice, not the thesis's (which evaluates
    one mean colour per ball, where speed does not matter).

    Parameters
    ----------
    system : SugenoSystem
        With ``space`` "hsv" or "lab".
    bits : int
        Bits kept per channel, 4…8 (table of 2^(3·bits) float32: 6 → 1 MB, 8 → 64 MB).
    """

    def __init__(self, system: SugenoSystem, bits: int = 6, *, chunk: int = 1 << 16):
        if not isinstance(system, SugenoSystem):
            raise TypeError(f"system: expected a SugenoSystem, got {type(system).__name__}")
        if not is_whole_number(bits) or not 4 <= bits <= 8:
            raise ValueError(f"bits: expected an integer in 4…8, got {bits!r}")
        self.system = system
        self.bits = int(bits)
        self.shift = 8 - self.bits
        n = 1 << self.bits
        levels = self.cell_centres()
        r, g, b = np.meshgrid(levels, levels, levels, indexing="ij")
        rgb = np.stack([r, g, b], axis=-1).reshape(-1, 3) / 255.0
        table = np.empty(rgb.shape[0], dtype=np.float32)
        for start in range(0, rgb.shape[0], chunk):
            part = rgb[start : start + chunk]
            table[start : start + chunk] = system.evaluate(system.inputs_from_rgb(part))
        self.table = table
        self.size = n

    def cell_centres(self) -> np.ndarray:
        """Grey level (0–255, float) at the centre of each quantisation cell."""
        step = 1 << self.shift
        return np.arange(1 << self.bits) * step + (step - 1) / 2.0

    def index(self, image) -> np.ndarray:
        """Flat table index of every pixel of a uint8 RGB image (..., 3)."""
        arr = np.asarray(image)
        if arr.dtype != np.uint8:
            raise ValueError(f"image: expected dtype uint8 (0–255) RGB, got {arr.dtype}")
        if arr.ndim == 0 or arr.shape[-1] != 3:
            raise ValueError(f"image: expected an array of shape (..., 3), got shape {arr.shape}")
        q = (arr >> self.shift).astype(np.uint32)
        return (q[..., 0] << (2 * self.bits)) | (q[..., 1] << self.bits) | q[..., 2]

    def __call__(self, image, *, order: str = "rgb") -> np.ndarray:
        """y (float32, NaN = no colour) for each pixel of a uint8 image of shape (..., 3)."""
        if order not in ("rgb", "bgr"):
            raise ValueError(f"order: expected 'rgb' or 'bgr', got {order!r}")
        arr = np.asarray(image)
        if order == "bgr" and arr.ndim >= 1:
            arr = arr[..., ::-1]
        return self.table[self.index(arr)]


def colour_map(image, system: SugenoSystem | ColourLUT, *, order: str = "rgb") -> np.ndarray:
    """Per-pixel Sugeno output y of a uint8 sRGB image.

    Parameters
    ----------
    image : ndarray (..., 3) uint8
        RGB (or BGR with ``order="bgr"``). For a float image, use
        :meth:`SugenoSystem.evaluate_rgb`.
    system : SugenoSystem or ColourLUT
        A ``SugenoSystem``: the **exact** path. Every pixel is looked up in the system's
        table of all 2²⁴ colours (:mod:`nao_fusion.core.colour_table`: built in a few
        seconds on first use, then cached on disk), which returns bit for bit
        ``system.evaluate(system.inputs_from_rgb(image))``, NaN in the same places.
        A ``ColourLUT``: the **approximate** path, a table of cell centres of the quantised
        cube (the same nearest colour as direct evaluation on about 96 % of a photo's pixels
        at 6 bits; ``benchmarks/bench_colour.py`` measures it).

    Returns
    -------
    ndarray, shape (...): y on the colour scale (float64 exact, float32 approximate), NaN = no colour.

    Raises
    ------
    TypeError
        ``system`` is neither.
    ValueError
        ``image`` is not uint8 or not of shape (..., 3); ``order`` unknown.
    """
    if isinstance(system, ColourLUT):
        return system(image, order=order)
    if isinstance(system, SugenoSystem):
        from nao_fusion.core.colour_table import colour_table

        return colour_table(system)(image, order=order)
    raise TypeError(f"system: expected a SugenoSystem or ColourLUT, got {type(system).__name__}")


def to_simpful(system: SugenoSystem, *, weighted: bool = False):
    """The same rule base as a simpful ``FuzzySystem`` (for oracle tests and benchmarks).

    Product AND and crisp outputs as in :class:`SugenoSystem`. simpful has no circular
    universe: a circular trapezoid is unrolled onto ``[a, a + period)`` and, when it crosses
    the period, cut into two plain trapezoids (``<label>xa`` and ``<label>xb``, shifted by one
    period) that every rule OR-s. simpful evaluates the plain weighted average, so the two
    systems agree only where the fired colours do not straddle the Cyan–Blue seam.

    Parameters
    ----------
    system : SugenoSystem
    weighted : bool
        Pass the rule weights as simpful ``WEIGHT``s. simpful 2.12 multiplies the rule's
        constant by its weight and leaves the weight out of the denominator, which is not
        what a weighted rule means here; keep False for a like-for-like comparison (with unit
        weights).

    Raises
    ------
    ImportError
        When simpful (a test extra) is not installed.
    """
    try:
        import simpful as sf
    except ImportError as error:  # pragma: no cover - simpful is a test extra
        raise ImportError("to_simpful needs simpful: pip install simpful") from error

    fs = sf.FuzzySystem(operators=["AND_PRODUCT"], show_banner=False, verbose=False)
    split = set()
    for var in system.variables:
        sets = []
        for label, mf in var.terms.items():
            pieces = mf.plain_trapezoids()  # simpful's trapezoids need finite shoulders
            if len(pieces) > 1:
                split.add((var.name, label))
            for suffix, p in pieces:
                sets.append(sf.FuzzySet(function=sf.Trapezoidal_MF(*p), term=label + suffix))
        fs.add_linguistic_variable(var.name, sf.LinguisticVariable(sets, concept=var.name))
    for name, constant in system.scale.items():
        fs.set_crisp_output_value(name, constant)
    rules = []
    for rule in system.rules:
        clauses = [
            f"(({v} IS {lab}xa) OR ({v} IS {lab}xb))" if (v, lab) in split else f"({v} IS {lab})"
            for v, lab in rule.premise
        ]
        line = f"IF {' AND '.join(clauses)} THEN (colour IS {rule.colour})"
        rules.append(f"{line} WEIGHT {rule.weight}" if weighted else line)
    fs.add_rules(rules)
    return fs
