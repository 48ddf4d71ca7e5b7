"""Belief functions (Dempster–Shafer theory) on a finite frame, batched in numpy.

The thesis fuses cameras with Dempster's rule and decides by maximum pignistic probability
(thesis §3.2, §3.3.1 "Combination and Decision", §4.2.5); its worked examples also compare
Yager's and Florea's rules (§3.3.2, Tables 3.3–3.5 and 3.8–3.10 — the numbers of those
tables are not available to us). This module holds that algebra:

* :class:`Frame` — up to 20 string labels; a subset is a bitmask (bit ``i`` = label ``i``).
* :class:`MassFunction` — a **batch** of mass functions with leading batch dimensions,
  stored sparsely as two padded arrays: ``focal`` (uint32 bitmasks, shape ``(..., F)``)
  and ``mass`` (float64, shape ``(..., F)``). Padding entries have mass 0 (and focal 0).
  A row may list the same focal set twice; every function treats the masses as summed.
* :func:`combine` — conjunctive, Dempster, disjunctive, Yager, Dubois–Prade, Florea, PCR6
  and mean, each on any number of sources; non-associative rules combine all sources at
  once; Denœux's cautious rule and its normalised form for sources that are not distinct
  (:func:`conjunctive_weights`, :func:`from_conjunctive_weights`), and
  :func:`contextual_discount` (one reliability per label) — the block at the end. :func:`conflict`, :func:`discount`, :func:`decide`, :func:`normalize`,
  :func:`florea_weights`.
* Dense conversion (``to_dense`` / ``from_dense``, length ``2**n`` in binary order: index
  = bitmask) with the exact fast Möbius / zeta transforms (:func:`subset_sum`,
  :func:`superset_sum` and their inverses) giving bel, pl, q and b of every subset.

Sparse combination enumerates the products of the sources' focal sets (``F1·F2·…`` terms
per row, vectorised over the batch: bitwise AND / OR of the focal arrays, products of the
masses), then merges equal focal sets of each row by a sort along the last axis and a
segment sum — no Python loop over rows. Large batches are processed in chunks of rows.
The associative parts (conjunctive, disjunctive — hence Dempster, Yager, Florea) fold the
sources one by one, merging in between, once the products exceed 64 per row, so many
sources do not blow up; Dubois–Prade and PCR6 always enumerate all sources at once, up to
:data:`MAX_TERMS_PER_ROW` products per row (:class:`CombinationSizeError` beyond).

References
----------
.. [Shafer1976] G. Shafer, *A Mathematical Theory of Evidence*, Princeton, 1976.
.. [Smets1990] P. Smets, "The combination of evidence in the transferable belief model",
   IEEE TPAMI 12(5), 447–458, 1990.
.. [SmetsKennes1994] P. Smets, R. Kennes, "The transferable belief model", Artificial
   Intelligence 66(2), 191–234, 1994.
.. [Yager1987] R. R. Yager, "On the Dempster–Shafer framework and new combination rules",
   Information Sciences 41, 93–137, 1987.
.. [DuboisPrade1988] D. Dubois, H. Prade, "Representation and combination of uncertainty
   with belief functions and possibility measures", Computational Intelligence 4(3),
   244–264, 1988.
.. [SmarandacheDezert2004] F. Smarandache, J. Dezert (eds.), *Advances and Applications
   of DSmT for Information Fusion*, vol. 1, American Research Press, 2004.
.. [MartinOsswald2006] A. Martin, C. Osswald, "A new generalization of the proportional
   conflict redistribution rule stable in terms of decision", in *Advances and
   Applications of DSmT for Information Fusion*, vol. 2, ch. 2, 2006.
.. [Florea2009] M. C. Florea, A.-L. Jousselme, É. Bossé, D. Grenier, "Robust combination
   rules for evidence theory", Information Fusion 10(2), 183–197, 2009.
.. [Kennes1992] R. Kennes, "Computational aspects of the Möbius transformation of graphs",
   IEEE TSMC 22(2), 201–223, 1992.
.. [Denoeux2008] T. Denœux, "Conjunctive and disjunctive combination of belief functions
   induced by nondistinct bodies of evidence", Artificial Intelligence 172(2–3), 234–264,
   2008.
.. [Mercier2008] D. Mercier, B. Quost, T. Denœux, "Refined modeling of sensor reliability
   in the belief function framework using contextual discounting", Information Fusion 9(2),
   246–258, 2008.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from nao_fusion.core.scalars import is_real_number, is_whole_number

__all__ = [
    "MAX_LABELS",
    "MAX_TERMS_PER_ROW",
    "RULES",
    "SUM_TOLERANCE",
    "CombinationSizeError",
    "DogmaticMassError",
    "Frame",
    "MassFunction",
    "TotalConflictError",
    "combine",
    "conflict",
    "conjunctive_weights",
    "contextual_discount",
    "decide",
    "decide_set",
    "discount",
    "florea_weights",
    "from_conjunctive_weights",
    "normalize",
    "subset_mobius",
    "subset_sum",
    "superset_mobius",
    "superset_sum",
]

MAX_LABELS = 20
"""Largest frame: subsets are uint32 bitmasks and dense vectors have ``2**n`` entries."""

SUM_TOLERANCE = 1e-9
"""Masses of one mass function must sum to 1 within this tolerance."""

RULES = (
    "conjunctive",
    "dempster",
    "disjunctive",
    "yager",
    "dubois_prade",
    "florea",
    "pcr6",
    "mean",
    "cautious",
    "normalized_cautious",
)
"""Combination rules understood by :func:`combine`."""

_SENTINEL = 1 << 20  # sort key of zero-mass terms: above every mask of ≤ 20 bits
_CHUNK_TERMS = 1 << 17  # rows × terms processed at once (bounds the temporary memory)
_FOLD_ABOVE = 64  # associative rules fold source by source above this many terms per row
_DENSE_LIMIT = 1 << 27  # largest number of dense entries to_dense() will allocate
_DENSE_RULES = ("conjunctive", "dempster", "disjunctive", "yager", "florea", "mean")
_ENUMERATING_RULES = ("dubois_prade", "pcr6")  # not associative: every product at once

MAX_TERMS_PER_ROW = 1 << 22
"""Most products of focal sets per mass function that Dubois–Prade or PCR6 may enumerate.

4 194 304 terms: a few hundred MB of temporaries and about a second per mass function.
Beyond, :func:`combine` raises :class:`CombinationSizeError` before allocating anything
(docs/design.md §4.25)."""
_KINDS = ("mass", "belief", "plausibility", "commonality", "implicability")


class DogmaticMassError(ValueError):
    """The cautious rule met a dogmatic mass (m(Ω) = 0): its commonalities have a zero.

    The canonical conjunctive weights need ln q(A) for every A, defined only when
    m(Ω) > 0 [Denoeux2008]_. Pass ``on_dogmatic="discount"`` to :func:`combine` to
    Shafer-discount each dogmatic mass by the reliability ``1 − dogmatic_discount`` first,
    or discount the sources yourself. Our choice (docs/design.md §4.28): a typed error by
    default, because a silent ε-discount changes the input.
    """


class TotalConflictError(ValueError):
    """Dempster's rule met total conflict (the conjunctive mass of the empty set is 1).

    Dempster's normalisation divides by ``1 - k``; with ``k = 1`` it is undefined. Pass
    ``on_total_conflict="vacuous"`` to :func:`combine` to get the vacuous mass instead.
    Thesis: not available (total conflict is not discussed); our choice (docs/design.md §4.9): a
    typed error, because the peer libraries fail silently there (empty result, NaN or
    division by zero; docs/design.md §7.1).
    """


class CombinationSizeError(ValueError):
    """A rule that enumerates every product of focal sets would exceed
    :data:`MAX_TERMS_PER_ROW` products per mass function.

    Dubois–Prade and PCR6 are not associative, so :func:`combine` forms all ``∏ F_i``
    products of the sources' focal-set counts at once (PCR6 keeps ``1 + s`` arrays of them):
    the count grows exponentially with the number of sources (3¹⁶ ≈ 4·10⁷ for 16 discounted
    colour masses). Our choice (docs/design.md §4.25): estimate the count first and refuse,
    naming what to do — fewer sources, ``simplify()`` to drop padded focal slots, or an
    associative rule, which folds the sources one by one.
    """


# --------------------------------------------------------------------------------------
# small helpers
# --------------------------------------------------------------------------------------

if hasattr(np, "bitwise_count"):

    def _popcount(a: np.ndarray) -> np.ndarray:
        return np.bitwise_count(a).astype(np.int64)

else:  # numpy < 2.0
    _POP8 = np.array([bin(i).count("1") for i in range(256)], dtype=np.int64)

    def _popcount(a: np.ndarray) -> np.ndarray:
        a = np.asarray(a, dtype=np.uint32)
        return (
            _POP8[a & 0xFF]
            + _POP8[(a >> 8) & 0xFF]
            + _POP8[(a >> 16) & 0xFF]
            + _POP8[(a >> 24) & 0xFF]
        )


def _first_index(bad: np.ndarray) -> tuple[int, ...]:
    """Batch index (tuple) of the first True entry of ``bad``."""
    if bad.ndim == 0:
        return ()
    return tuple(int(i) for i in np.argwhere(bad)[0])


def _scalar_or_array(a: np.ndarray) -> Any:
    """Return a numpy scalar for 0-d arrays (batch shape ()), the array otherwise."""
    return a[()] if a.ndim == 0 else a


_BLOCK_BYTES = 64 << 20  # chunk results are merged into blocks of about this size


def _pad_concat(parts: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """Concatenate row chunks of (focal, mass) with different widths, padding with 0.

    Consumes ``parts``: each chunk is dropped from the list once copied into the (lazily
    zeroed) result, so the peak memory is about one copy of the result, not three
    (padded copies, then their concatenation). :func:`combine` first merges its small chunk
    results into blocks of :data:`_BLOCK_BYTES` (allocated with ``mmap`` by the C library,
    so memory freed is given back), so that 10⁶ pairs of 9 focal sets stay under 1.5 GB
    (``benchmarks/bench_memory.py``).
    """
    if len(parts) == 1:
        return parts.pop()
    width = max(f.shape[1] for f, _ in parts)
    rows = sum(f.shape[0] for f, _ in parts)
    focal = np.zeros((rows, width), dtype=np.uint32)
    mass = np.zeros((rows, width))
    parts.reverse()  # pop() from the end takes the chunks in order
    start = 0
    while parts:
        f, m = parts.pop()
        stop = start + f.shape[0]
        focal[start:stop, : f.shape[1]] = f
        mass[start:stop, : m.shape[1]] = m
        start = stop
        del f, m
    return focal, mass


def _aggregate(focal: np.ndarray, mass: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge equal focal sets of each row and drop zero masses.

    Parameters
    ----------
    focal : ndarray of uint32, shape (B, T)
    mass : ndarray of float64, shape (B, T)

    Returns
    -------
    focal, mass : ndarrays of shape (B, F')
        Per row: the distinct focal sets of nonzero mass in increasing bitmask order,
        each with the sum of its masses, then padding (focal 0, mass 0). ``F'`` is the
        largest count of distinct focal sets over the rows (at least 1).

    Notes
    -----
    One sort along the last axis of keys that pack the bitmask and the term position
    (``mask << 8 | t``, so no separate argsort is needed), then a segment sum with
    ``np.bincount``; no Python loop over rows.
    """
    n_rows, n_terms = focal.shape
    sentinel = np.uint32(_SENTINEL)  # above every bitmask: zero-mass terms sort last
    key = np.where(mass != 0, focal, sentinel)
    if n_terms == 1:
        return np.where(key == sentinel, 0, key).astype(np.uint32), mass.copy()
    idx = np.int32 if n_rows * (n_terms + 1) < 2**31 - 1 else np.intp
    if n_terms <= 256:  # (mask << 8 | t) < 2**29 fits in uint32
        packed = key << np.uint32(8)
        packed |= np.arange(n_terms, dtype=np.uint32)
        packed.sort(axis=1)
        order = (packed & np.uint32(0xFF)).astype(idx)
        packed >>= np.uint32(8)
        key = packed
    else:
        order = np.argsort(key, axis=1).astype(idx)
        key = np.take_along_axis(key, order, axis=1)
    order += (np.arange(n_rows, dtype=idx) * n_terms)[:, None]
    mass = mass.ravel()[order]
    start = np.empty(key.shape, dtype=bool)
    start[:, 0] = True
    np.not_equal(key[:, 1:], key[:, :-1], out=start[:, 1:])
    seg = np.cumsum(start.ravel(), dtype=idx).reshape(n_rows, n_terms)
    seg -= seg[:, :1].copy()
    # distinct valid sets per row: the last segment index + 1, minus the zero-mass segment
    # (present iff the row's last key is the sentinel, which sorts last)
    tail = key[:, -1] == sentinel
    width = max(int((seg[:, -1] + 1 - tail).max(initial=0)), 1)
    # one spare column receives the zero-mass segment; it is cut off at the end
    seg += (np.arange(n_rows, dtype=idx) * (width + 1))[:, None]
    size = n_rows * (width + 1)
    out_mass = np.bincount(seg.ravel(), weights=mass.ravel(), minlength=size)
    out_focal = np.zeros(size, dtype=np.uint32)
    out_focal[seg] = np.where(key == sentinel, np.uint32(0), key)  # equal keys per segment
    out_focal = out_focal.reshape(n_rows, width + 1)[:, :width]
    out_mass = out_mass.reshape(n_rows, width + 1)[:, :width]
    return np.ascontiguousarray(out_focal), np.ascontiguousarray(out_mass)


def _rows_per_chunk(terms_per_row: int) -> int:
    return max(1, _CHUNK_TERMS // max(terms_per_row, 1))


# --------------------------------------------------------------------------------------
# fast Möbius / zeta transforms (dense vectors in binary order)
# --------------------------------------------------------------------------------------


def _fmt(x: np.ndarray, superset: bool, inverse: bool) -> np.ndarray:
    x = np.array(x, dtype=np.float64, copy=True, order="C")
    if x.ndim == 0:
        raise ValueError("x: expected an array of shape (..., 2**n), got a scalar")
    size = x.shape[-1]
    n = size.bit_length() - 1
    if size < 1 or (1 << n) != size:
        raise ValueError(f"x: expected a last axis of length 2**n, got length {size}")
    lead = x.shape[:-1]
    for i in range(n):
        v = x.reshape((*lead, 1 << (n - 1 - i), 2, 1 << i))
        lo, hi = v[..., 0, :], v[..., 1, :]
        if superset:
            if inverse:
                lo -= hi
            else:
                lo += hi
        elif inverse:
            hi -= lo
        else:
            hi += lo
    return x


def subset_sum(x: np.ndarray) -> np.ndarray:
    """Zeta transform over subsets: ``y[A] = Σ_{B ⊆ A} x[B]`` (mass → implicability b).

    Parameters
    ----------
    x : array_like, shape (..., 2**n)
        Vectors in binary order (index = bitmask of the subset).

    Returns
    -------
    ndarray, shape (..., 2**n)
        Exact (additions only), ``n·2**(n-1)`` additions per vector [Kennes1992]_.
    """
    return _fmt(x, superset=False, inverse=False)


def subset_mobius(x: np.ndarray) -> np.ndarray:
    """Möbius inverse of :func:`subset_sum`: ``x[A] = Σ_{B ⊆ A} (-1)^|A∖B| y[B]``."""
    return _fmt(x, superset=False, inverse=True)


def superset_sum(x: np.ndarray) -> np.ndarray:
    """Zeta transform over supersets: ``y[A] = Σ_{B ⊇ A} x[B]`` (mass → commonality q)."""
    return _fmt(x, superset=True, inverse=False)


def superset_mobius(x: np.ndarray) -> np.ndarray:
    """Möbius inverse of :func:`superset_sum` (commonality q → mass)."""
    return _fmt(x, superset=True, inverse=True)


# --------------------------------------------------------------------------------------
# Frame
# --------------------------------------------------------------------------------------


def _checked_batch_shape(batch_shape) -> tuple[int, ...]:
    """``batch_shape`` (a count or a sequence of counts ≥ 0) as a tuple, else ``TypeError``
    or ``ValueError`` naming it."""
    if is_whole_number(batch_shape):
        shape: tuple | None = (batch_shape,)
    else:
        try:
            shape = tuple(batch_shape)
        except TypeError:
            shape = None
    if shape is None or not all(is_whole_number(n) for n in shape):
        raise TypeError(f"batch_shape: expected a count or a tuple of counts, got {batch_shape!r}")
    if any(n < 0 for n in shape):
        raise ValueError(f"batch_shape: expected counts ≥ 0, got {batch_shape!r}")
    return tuple(int(n) for n in shape)


class Frame:
    """A frame of discernment Ω: an ordered set of 1 to 20 string labels.

    Subsets of Ω are bitmasks: bit ``i`` stands for ``labels[i]``; ∅ is 0 and Ω is
    ``2**n - 1``. Strings are labels, never split into letters: the subset spec ``"red"``
    means ``{"red"}``.

    Parameters
    ----------
    labels : sequence of str
        Distinct labels, e.g. ``nao_fusion.core.colours.COLOURS``.

    Raises
    ------
    TypeError
        ``labels`` is a single string or holds something other than strings.
    ValueError
        empty frame, duplicate labels, more than 20 labels.

    Examples
    --------
    >>> f = Frame(["red", "pink", "blue"])
    >>> f.to_mask(("red", "blue")), f.to_labels(5)
    (5, ('red', 'blue'))
    """

    __slots__ = ("_index", "_labels")

    def __init__(self, labels: Sequence[str]):
        if isinstance(labels, str | bytes):
            raise TypeError(
                f"labels: expected a sequence of label strings, got the single string "
                f"{labels!r} (strings are labels, never split into letters; write [{labels!r}])"
            )
        if isinstance(labels, Frame):
            labels = labels.labels
        try:
            labels = tuple(labels)
        except TypeError:
            raise TypeError(
                f"labels: expected a sequence of strings, got {type(labels).__name__}"
            ) from None
        if not labels:
            raise ValueError("labels: the frame is empty; expected 1 to 20 labels")
        for label in labels:
            if not isinstance(label, str):
                raise TypeError(
                    f"labels: expected strings, got {label!r} of type {type(label).__name__}"
                )
        if len(labels) > MAX_LABELS:
            raise ValueError(
                f"labels: at most {MAX_LABELS} labels are supported, got {len(labels)}"
            )
        seen: set[str] = set()
        dupes = sorted({lab for lab in labels if lab in seen or seen.add(lab)})
        if dupes:
            raise ValueError(f"labels: duplicate labels {dupes}")
        self._labels = labels
        self._index = {lab: i for i, lab in enumerate(labels)}

    # -- basic protocol -------------------------------------------------------------
    @property
    def labels(self) -> tuple[str, ...]:
        """The labels in frame order (also the subset spec of Ω)."""
        return self._labels

    @property
    def n(self) -> int:
        """Number of labels."""
        return len(self._labels)

    @property
    def omega(self) -> int:
        """Bitmask of Ω, ``2**n - 1``."""
        return (1 << len(self._labels)) - 1

    def __len__(self) -> int:
        return len(self._labels)

    def __iter__(self):
        return iter(self._labels)

    def __contains__(self, label: object) -> bool:
        return label in self._index

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Frame) and other._labels == self._labels

    def __hash__(self) -> int:
        return hash(self._labels)

    def __repr__(self) -> str:
        return f"Frame({list(self._labels)!r})"

    # -- subsets ---------------------------------------------------------------------
    def index(self, label: str) -> int:
        """Position of ``label`` in the frame; ValueError naming the label if unknown."""
        try:
            return self._index[label]
        except (KeyError, TypeError):
            raise ValueError(
                f"unknown label {label!r}; the frame's labels are {list(self._labels)}"
            ) from None

    def to_mask(self, subset: Any) -> int:
        """Bitmask of a subset spec.

        Parameters
        ----------
        subset : str, iterable of str, or int
            A single label (``"red"`` → {red}), an iterable of labels (tuple, list, set,
            frozenset; ``()`` is ∅, ``frame.labels`` is Ω), or an int taken as a bitmask.

        Returns
        -------
        int
        """
        if isinstance(subset, str):
            return 1 << self.index(subset)
        if is_whole_number(subset):
            mask = int(subset)
            if not 0 <= mask <= self.omega:
                raise ValueError(
                    f"subset: bitmask {mask} is outside a frame of {self.n} labels "
                    f"(expected 0 … {self.omega})"
                )
            return mask
        try:
            items = list(subset)
        except TypeError:
            raise TypeError(
                f"subset: expected a label, an iterable of labels or an int bitmask, "
                f"got {type(subset).__name__}"
            ) from None
        mask = 0
        for label in items:
            if not isinstance(label, str):
                raise TypeError(f"subset: expected labels (str) inside {subset!r}, got {label!r}")
            mask |= 1 << self.index(label)
        return mask

    def to_masks(self, subsets: Iterable[Any]) -> np.ndarray:
        """uint32 array of the bitmasks of several subset specs."""
        return np.array([self.to_mask(s) for s in subsets], dtype=np.uint32)

    def to_labels(self, mask: int) -> tuple[str, ...]:
        """Labels of a bitmask, in frame order (``()`` for ∅)."""
        mask = self.to_mask(int(mask))
        return tuple(lab for i, lab in enumerate(self._labels) if mask >> i & 1)

    def singletons(self) -> np.ndarray:
        """uint32 array ``[1, 2, 4, …]``: the bitmask of each label's singleton."""
        return (np.uint32(1) << np.arange(self.n, dtype=np.uint32)).astype(np.uint32)

    # -- constructors ----------------------------------------------------------------
    def _dict_arrays(self, masses: Mapping[Any, float], what: str) -> tuple[list, list]:
        if isinstance(masses, MassFunction):
            raise TypeError(f"{what}: expected a dict of subset → mass, got a MassFunction")
        if not isinstance(masses, Mapping):
            raise TypeError(
                f"{what}: expected a dict mapping subsets to masses, got {type(masses).__name__}"
            )
        if not masses:
            raise ValueError(f"{what}: the dict is empty; expected at least one focal set")
        focal, mass = [], []
        for subset, value in masses.items():
            focal.append(self.to_mask(subset))
            if not is_real_number(value):
                raise TypeError(f"{what}: mass of {subset!r} must be a real number, got {value!r}")
            mass.append(float(value))
        return focal, mass

    def mass(self, masses: Mapping[Any, float]) -> MassFunction:
        """One mass function (batch shape ``()``) from a dict ``{subset spec: mass}``.

        Keys naming the same subset (``("red", "pink")`` and ``("pink", "red")``) are
        summed. Masses are validated (finite, ≥ 0, sum 1 within 1e-9).
        """
        focal, mass = self._dict_arrays(masses, "masses")
        return MassFunction(self, np.array(focal, dtype=np.uint32), np.array(mass))

    def stack(self, items: Sequence[Mapping[Any, float] | MassFunction]) -> MassFunction:
        """A batch of shape ``(N,)`` from N dicts (or MassFunctions of batch shape ``()``)."""
        if isinstance(items, Mapping | MassFunction):
            raise TypeError("items: expected a sequence of dicts, got a single one; use Frame.mass")
        rows = []
        for i, item in enumerate(items):
            if isinstance(item, MassFunction):
                if item.frame != self:
                    raise ValueError(f"items[{i}]: frames differ: {item.frame} vs {self}")
                if item.batch_shape != ():
                    raise ValueError(f"items[{i}]: expected batch shape (), got {item.batch_shape}")
                rows.append((item.focal.tolist(), item.mass.tolist()))
            else:
                rows.append(self._dict_arrays(item, f"items[{i}]"))
        if not rows:
            raise ValueError("items: expected at least one mass function, got none")
        width = max(len(f) for f, _ in rows)
        focal = np.zeros((len(rows), width), dtype=np.uint32)
        mass = np.zeros((len(rows), width))
        for i, (f, m) in enumerate(rows):
            focal[i, : len(f)] = f
            mass[i, : len(m)] = m
        return MassFunction(self, focal, mass)

    def vacuous(self, batch_shape: int | tuple[int, ...] = ()) -> MassFunction:
        """The vacuous mass function m(Ω) = 1 (total ignorance), broadcast to ``batch_shape``."""
        shape = _checked_batch_shape(batch_shape)
        focal = np.full((*shape, 1), self.omega, dtype=np.uint32)
        return MassFunction(self, focal, np.ones((*shape, 1)), validate=False)

    def categorical(self, subset: Any, batch_shape: int | tuple[int, ...] = ()) -> MassFunction:
        """The categorical mass function m(A) = 1 on one subset spec ``A``."""
        shape = _checked_batch_shape(batch_shape)
        focal = np.full((*shape, 1), self.to_mask(subset), dtype=np.uint32)
        return MassFunction(self, focal, np.ones((*shape, 1)), validate=False)

    def from_dense(self, values: np.ndarray, kind: str = "mass") -> MassFunction:
        """Shortcut for :meth:`MassFunction.from_dense` on this frame."""
        return MassFunction.from_dense(self, values, kind=kind)


# --------------------------------------------------------------------------------------
# MassFunction
# --------------------------------------------------------------------------------------


class MassFunction:
    """A batch of mass functions on one :class:`Frame`, stored sparsely.

    Parameters
    ----------
    frame : Frame
    focal : array_like of int, shape (..., F)
        Bitmasks of the focal sets of each mass function (bit ``i`` = ``frame.labels[i]``).
        The leading dimensions are the batch shape.
    mass : array_like of float, shape (..., F)
        Their masses. Padding entries have mass 0. A focal set listed twice in a row
        counts with the sum of its masses. ``m(∅) > 0`` (open world, [Smets1990]_) is
        allowed.
    validate : bool
        Check the arrays (default True). Internal results skip it.

    Raises
    ------
    TypeError
        non-integer ``focal`` or non-real ``mass``.
    ValueError
        shapes differ; a bitmask outside the frame; a NaN/infinite or negative mass;
        masses of a mass function that do not sum to 1 within 1e-9.
    """

    __slots__ = ("focal", "frame", "mass")
    __array_priority__ = 100  # keep numpy from broadcasting over MassFunction objects

    def __init__(self, frame: Frame, focal: Any, mass: Any, *, validate: bool = True):
        if not isinstance(frame, Frame):
            raise TypeError(f"frame: expected a Frame, got {type(frame).__name__}")
        if validate:
            focal, mass = _validate_arrays(frame, focal, mass)
        self.frame = frame
        self.focal = focal
        self.mass = mass

    # -- shape -------------------------------------------------------------------------
    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Leading (batch) dimensions."""
        return self.focal.shape[:-1]

    @property
    def ndim(self) -> int:
        """Number of batch dimensions."""
        return self.focal.ndim - 1

    @property
    def size(self) -> int:
        """Number of mass functions in the batch."""
        return math.prod(self.batch_shape)

    @property
    def n_focal(self) -> int:
        """Width F of the padded focal arrays (an upper bound on focal sets per function)."""
        return self.focal.shape[-1]

    def __len__(self) -> int:
        if self.ndim == 0:
            raise TypeError("len() of a MassFunction with batch shape ()")
        return self.batch_shape[0]

    def __iter__(self):
        if self.ndim == 0:
            raise TypeError("iteration over a MassFunction with batch shape ()")
        for i in range(len(self)):
            yield self[i]

    def __getitem__(self, index: Any) -> MassFunction:
        """Index the batch with any numpy index (ints, slices, boolean or integer arrays)."""
        rows = np.arange(self.size).reshape(self.batch_shape)[index]
        focal = self.focal.reshape(self.size, -1)[rows]
        mass = self.mass.reshape(self.size, -1)[rows]
        return MassFunction(self.frame, focal, mass, validate=False)

    def reshape(self, *shape: int | tuple[int, ...]) -> MassFunction:
        """The same mass functions with a new batch shape."""
        if len(shape) == 1 and isinstance(shape[0], tuple | list):
            shape = tuple(shape[0])
        new = np.empty(self.batch_shape, dtype=np.int8).reshape(shape).shape
        f = self.n_focal
        return MassFunction(
            self.frame,
            self.focal.reshape((*new, f)),
            self.mass.reshape((*new, f)),
            validate=False,
        )

    def ravel(self) -> MassFunction:
        """The batch flattened to shape ``(size,)``."""
        return self.reshape(self.size)

    def broadcast_to(self, batch_shape: tuple[int, ...]) -> MassFunction:
        """The batch broadcast to ``batch_shape`` (copies)."""
        shape = (*tuple(batch_shape), self.n_focal)
        return MassFunction(
            self.frame,
            np.broadcast_to(self.focal, shape).copy(),
            np.broadcast_to(self.mass, shape).copy(),
            validate=False,
        )

    def simplify(self) -> MassFunction:
        """Canonical form: equal focal sets merged, zero masses dropped, masks sorted."""
        f, m = _aggregate(self.focal.reshape(self.size, -1), self.mass.reshape(self.size, -1))
        shape = (*self.batch_shape, f.shape[1])
        return MassFunction(self.frame, f.reshape(shape), m.reshape(shape), validate=False)

    # -- conversions -----------------------------------------------------------------
    def to_dict(self) -> dict[frozenset[str], float]:
        """``{frozenset of labels: mass}`` of the focal sets with positive mass.

        Only for batch shape ``()``; index a batch first (``m[i].to_dict()``).
        """
        if self.ndim != 0:
            raise ValueError(
                f"to_dict: expected batch shape (), got {self.batch_shape}; "
                "index the batch first, e.g. m[0].to_dict()"
            )
        out: dict[frozenset[str], float] = {}
        for mask, value in zip(self.focal.tolist(), self.mass.tolist(), strict=True):
            if value != 0.0:
                key = frozenset(self.frame.to_labels(mask))
                out[key] = out.get(key, 0.0) + value
        return out

    def to_dense(self, kind: str = "mass") -> np.ndarray:
        """Dense vectors over all ``2**n`` subsets, in binary order (index = bitmask).

        Parameters
        ----------
        kind : {"mass", "belief", "plausibility", "commonality", "implicability"}
            ``belief``: bel(A) = Σ_{∅≠B⊆A} m(B); ``plausibility``: pl(A) = Σ_{B∩A≠∅} m(B);
            ``commonality``: q(A) = Σ_{B⊇A} m(B); ``implicability``: b(A) = Σ_{B⊆A} m(B)
            (= bel + m(∅)). Computed by the exact fast zeta transforms [Kennes1992]_.

        Returns
        -------
        ndarray of float64, shape (..., 2**n)
        """
        kind = _check_kind(kind)
        n = self.frame.n
        rows = self.size
        if rows * (1 << n) > _DENSE_LIMIT:
            raise ValueError(
                f"to_dense: {rows} mass functions × 2**{n} subsets exceeds the dense limit "
                f"of {_DENSE_LIMIT} entries; use the sparse methods (belief(A), …) instead"
            )
        flat = (
            self.focal.reshape(rows, -1).astype(np.int64)
            + (np.arange(rows, dtype=np.int64) << n)[:, None]
        )
        m = np.bincount(
            flat.ravel(), weights=self.mass.reshape(rows, -1).ravel(), minlength=rows << n
        ).reshape((*self.batch_shape, 1 << n))
        if kind == "mass":
            return m
        if kind == "commonality":
            return superset_sum(m)
        b = subset_sum(m)
        if kind == "implicability":
            return b
        if kind == "belief":
            return b - m[..., :1]
        return b[..., -1:] - b[..., ::-1]  # plausibility: pl(A) = b(Ω) − b(Ā)

    @classmethod
    def from_dense(cls, frame: Frame, values: Any, kind: str = "mass") -> MassFunction:
        """Build from dense vectors of shape ``(..., 2**n)`` (binary order).

        ``kind`` says what the vectors hold (see :meth:`to_dense`); bel, pl, b and q are
        turned into masses by the exact Möbius inverses. For ``belief`` the mass of ∅ is
        taken as ``1 − bel(Ω)``; for ``plausibility`` the masses are assumed to sum to 1.
        The resulting masses are validated like any input.
        """
        if not isinstance(frame, Frame):
            raise TypeError(f"frame: expected a Frame, got {type(frame).__name__}")
        kind = _check_kind(kind)
        values = np.asarray(values, dtype=np.float64)
        size = 1 << frame.n
        if values.ndim == 0 or values.shape[-1] != size:
            raise ValueError(
                f"values: expected shape (..., {size}) for a frame of {frame.n} labels, "
                f"got {values.shape}"
            )
        if not np.all(np.isfinite(values)):
            raise ValueError("values: NaN or infinite entries")
        if kind == "mass":
            m = values
        elif kind == "commonality":
            m = superset_mobius(values)
        elif kind == "implicability":
            m = subset_mobius(values)
        elif kind == "belief":
            m = subset_mobius(values + (1.0 - values[..., -1:]))
        else:
            m = subset_mobius(1.0 - values[..., ::-1])
        if kind != "mass":  # rounding of the inverse transforms: exact zeros stay zeros
            m = np.where(np.abs(m) <= 1e-13, 0.0, m)
        return _from_dense_masses(frame, m, validate=True)

    # -- values of one subset --------------------------------------------------------
    def _query(self, subset: Any) -> np.ndarray:
        return _query_masks(self.frame, subset)

    def mass_of(self, subset: Any) -> Any:
        """m(A) for a subset spec ``A`` (or an int array of bitmasks broadcast on the batch)."""
        a = self._query(subset)
        return _scalar_or_array(np.sum(self.mass * (self.focal == a[..., None]), axis=-1))

    def belief(self, subset: Any) -> Any:
        """bel(A) = Σ_{∅ ≠ B ⊆ A} m(B), shape = batch shape."""
        a = self._query(subset)[..., None]
        inside = ((self.focal & ~a) == 0) & (self.focal != 0)
        return _scalar_or_array(np.sum(self.mass * inside, axis=-1))

    def plausibility(self, subset: Any) -> Any:
        """pl(A) = Σ_{B ∩ A ≠ ∅} m(B), shape = batch shape."""
        a = self._query(subset)[..., None]
        return _scalar_or_array(np.sum(self.mass * ((self.focal & a) != 0), axis=-1))

    def commonality(self, subset: Any) -> Any:
        """q(A) = Σ_{B ⊇ A} m(B), shape = batch shape (q(∅) = Σ m = 1)."""
        a = self._query(subset)[..., None]
        return _scalar_or_array(np.sum(self.mass * ((self.focal & a) == a), axis=-1))

    def empty_mass(self) -> Any:
        """m(∅), shape = batch shape."""
        return self.mass_of(0)

    def pignistic(self, *, if_empty: str = "raise") -> np.ndarray:
        """Pignistic probability BetP, shape ``(..., n)`` in frame order.

        BetP(ω) = Σ_{B ∋ ω} m(B) / (|B| · (1 − m(∅))) [SmetsKennes1994]_ (thesis §3.3.1:
        the decision is the maximum of BetP). The denominator is computed as
        Σ_{B ≠ ∅} m(B), which equals 1 − m(∅) and makes each row sum to 1 exactly.

        Parameters
        ----------
        if_empty : {"raise", "uniform", "nan"}
            What to do where m(∅) = 1 (BetP is then undefined: no mass is left on Ω).
            ``"raise"`` (default): ValueError naming the first such batch element;
            ``"uniform"``: 1/n for every label (the BetP of the vacuous mass; our choice:
            a completely conflicting body of evidence says nothing about Ω);
            ``"nan"``: NaN rows, when the caller asked for them explicitly.
        """
        return _pignistic(self, if_empty)

    # -- delegating methods (the functions hold the maths) ---------------------------
    def combine(self, *others: MassFunction, rule: str = "dempster", **options) -> MassFunction:
        """``combine([self, *others], rule=rule, **options)``."""
        return combine([self, *others], rule=rule, **options)

    def discount(self, reliability: Any) -> MassFunction:
        """``discount(self, reliability)`` (Shafer discounting)."""
        return discount(self, reliability)

    def normalize(self, *, on_total_conflict: str = "raise") -> MassFunction:
        """``normalize(self)``: Dempster's normalisation (m(∅) shared out proportionally)."""
        return normalize(self, on_total_conflict=on_total_conflict)

    def decide(
        self, criterion: str = "pignistic", reject: float | None = None, *, ties: str = "first"
    ) -> Any:
        """``decide(self, criterion, reject, ties=ties)``."""
        return decide(self, criterion=criterion, reject=reject, ties=ties)

    def allclose(self, other: MassFunction, atol: float = 1e-9) -> bool:
        """True when both batches hold the same masses (after merging) within ``atol``."""
        if not isinstance(other, MassFunction):
            raise TypeError(f"other: expected a MassFunction, got {type(other).__name__}")
        if other.frame != self.frame:
            return False
        try:
            shape = np.broadcast_shapes(self.batch_shape, other.batch_shape)
        except ValueError:
            return False
        a, b = self.broadcast_to(shape), other.broadcast_to(shape)
        rows = math.prod(shape)
        focal = np.concatenate([a.focal.reshape(rows, -1), b.focal.reshape(rows, -1)], axis=1)
        mass = np.concatenate([a.mass.reshape(rows, -1), -b.mass.reshape(rows, -1)], axis=1)
        _, diff = _aggregate(focal, mass)
        return bool(np.all(np.abs(diff) <= atol))

    def __repr__(self) -> str:
        if self.ndim == 0:
            body = ", ".join(
                f"{_subset_repr(self.frame, k)}: {v:.6g}"
                for k, v in zip(self.focal.tolist(), self.mass.tolist(), strict=True)
                if v != 0.0
            )
            return f"MassFunction({{{body}}})"
        return (
            f"MassFunction(batch_shape={self.batch_shape}, n_focal={self.n_focal}, "
            f"frame of {self.frame.n} labels)"
        )


def _subset_repr(frame: Frame, mask: int) -> str:
    if mask == 0:
        return "∅"
    if mask == frame.omega:
        return "Ω"
    return repr(frame.to_labels(mask))


# --------------------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------------------


def _check_kind(kind: str) -> str:
    if kind not in _KINDS:
        raise ValueError(f"kind: expected one of {list(_KINDS)}, got {kind!r}")
    return kind


def _validate_arrays(frame: Frame, focal: Any, mass: Any) -> tuple[np.ndarray, np.ndarray]:
    focal = np.asarray(focal)
    mass_in = np.asarray(mass)
    if focal.dtype == bool or not np.issubdtype(focal.dtype, np.integer):
        raise TypeError(f"focal: expected an integer array of bitmasks, got dtype {focal.dtype}")
    if mass_in.dtype == bool or not (
        np.issubdtype(mass_in.dtype, np.floating) or np.issubdtype(mass_in.dtype, np.integer)
    ):
        raise TypeError(f"mass: expected a real array, got dtype {mass_in.dtype}")
    if focal.ndim == 0 or focal.shape != mass_in.shape:
        raise ValueError(
            f"focal and mass: expected two arrays of the same shape (..., F), "
            f"got {focal.shape} and {mass_in.shape}"
        )
    if focal.shape[-1] == 0:
        raise ValueError("focal and mass: expected at least one focal set (F ≥ 1), got F = 0")
    if focal.size and (focal.min() < 0 or focal.max() > frame.omega):
        bad = (focal < 0) | (focal > frame.omega)
        where = _first_index(bad.any(axis=-1))
        value = int(focal[bad][0])
        raise ValueError(
            f"focal: bitmask {value} at batch index {where} is outside a frame of "
            f"{frame.n} labels (expected 0 … {frame.omega})"
        )
    mass = np.array(mass_in, dtype=np.float64)  # copy: the object owns its arrays
    focal = np.array(focal, dtype=np.uint32)
    finite = np.isfinite(mass)
    if not finite.all():
        where = _first_index(~finite.all(axis=-1))
        raise ValueError(f"mass: NaN or infinite value at batch index {where}")
    if (mass < 0).any():
        neg = mass < 0
        where = _first_index(neg.any(axis=-1))
        value = float(mass[neg][0])
        raise ValueError(f"mass: negative value {value:g} at batch index {where}")
    total = mass.sum(axis=-1)
    off = np.abs(total - 1.0) > SUM_TOLERANCE
    if off.any():
        where = _first_index(off)
        value = float(np.asarray(total)[where])
        raise ValueError(
            f"mass: masses sum to {value:.12g} at batch index {where}, expected 1 "
            f"within {SUM_TOLERANCE:g}"
        )
    return focal, mass


def _query_masks(frame: Frame, subset: Any) -> np.ndarray:
    """Bitmask(s) of a query as a uint32 array (0-d for one subset spec)."""
    if isinstance(subset, np.ndarray):
        if subset.dtype == bool or not np.issubdtype(subset.dtype, np.integer):
            raise TypeError(f"subset: expected an integer array of bitmasks, got {subset.dtype}")
        if subset.size and (subset.min() < 0 or subset.max() > frame.omega):
            raise ValueError(
                f"subset: bitmasks must lie in 0 … {frame.omega} for a frame of {frame.n} labels"
            )
        return subset.astype(np.uint32)
    return np.asarray(frame.to_mask(subset), dtype=np.uint32)


def _from_dense_masses(frame: Frame, m: np.ndarray, validate: bool) -> MassFunction:
    """Sparse MassFunction from dense masses (..., 2**n): the nonzero entries of each row."""
    lead = m.shape[:-1]
    rows = math.prod(lead)
    m2 = m.reshape(rows, -1)
    nonzero = m2 != 0
    counts = nonzero.sum(axis=1)
    width = max(int(counts.max(initial=0)), 1)
    pos = np.cumsum(nonzero, axis=1) - 1
    r, c = np.nonzero(nonzero)
    focal = np.zeros((rows, width), dtype=np.uint32)
    mass = np.zeros((rows, width))
    focal[r, pos[r, c]] = c
    mass[r, pos[r, c]] = m2[r, c]
    focal = focal.reshape((*lead, width))
    mass = mass.reshape((*lead, width))
    return MassFunction(frame, focal, mass, validate=validate)


def _sources(masses: Any, what: str = "masses") -> tuple[list[MassFunction], tuple[int, ...]]:
    """Check a sequence of MassFunctions: same frame, broadcastable batch shapes."""
    if isinstance(masses, MassFunction):
        raise TypeError(
            f"{what}: expected a sequence of MassFunction (e.g. [m1, m2]), got one MassFunction"
        )
    try:
        sources = list(masses)
    except TypeError:
        raise TypeError(
            f"{what}: expected a sequence of MassFunction, got {type(masses).__name__}"
        ) from None
    if not sources:
        raise ValueError(f"{what}: expected at least one MassFunction, got an empty sequence")
    for i, s in enumerate(sources):
        if not isinstance(s, MassFunction):
            raise TypeError(f"{what}[{i}]: expected a MassFunction, got {type(s).__name__}")
    frame = sources[0].frame
    for i, s in enumerate(sources[1:], start=1):
        if s.frame != frame:
            raise ValueError(
                f"{what}: frames differ between sources: source 0 has {frame}, "
                f"source {i} has {s.frame}"
            )
    try:
        shape = np.broadcast_shapes(*(s.batch_shape for s in sources))
    except ValueError:
        raise ValueError(
            f"{what}: batch shapes {[s.batch_shape for s in sources]} do not broadcast"
        ) from None
    return sources, shape


# --------------------------------------------------------------------------------------
# combination
# --------------------------------------------------------------------------------------


def florea_weights(k: Any, family: str = "rational", x: float = 0.9) -> tuple[Any, Any]:
    """Weights (α, β) of Florea's robust rule m = β(k)·m∩ + α(k)·m∪ [Florea2009]_.

    Parameters
    ----------
    k : float or ndarray
        Conflict, the conjunctive mass of ∅, in [0, 1].
    family : {"rational", "log"}
        ``"rational"`` (default, docs/design.md §4.8): α = k/(1−k+k²), β = (1−k)/(1−k+k²).
        ``"log"``: with L = ln((1+x)/x), β = ln((1+x)/(k+x))/L (conjunctive weight) and
        α = ln((1+x)^k (k+x)^(1−k)/x)/L (disjunctive weight). This is ibelief's
        criterion 7 with the pairing of the two weights corrected: ibelief multiplies
        them the other way round, and its output does not sum to 1 (docs/design.md §7.1).
    x : float
        Parameter of the log family, > 0 (ibelief fixes 0.9; thesis: not available).

    Returns
    -------
    alpha, beta
        Both families satisfy α + β(1 − k) = 1, α(0) = 0, β(0) = 1, α(1) = 1, β(1) = 0:
        the rule is conjunctive (= Dempster) at k = 0 and disjunctive at k = 1.
    """
    try:
        k = np.asarray(k, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(
            f"k: expected a conflict or an array of conflicts in [0, 1], got {k!r}"
        ) from None
    if not np.all((k >= 0) & (k <= 1)):  # NaN fails too
        bad = k[~((k >= 0) & (k <= 1))].flat[0]
        raise ValueError(f"k: expected conflicts in [0, 1], got {float(bad)}")
    if family == "rational":
        d = 1.0 - k + k * k
        return _scalar_or_array(k / d), _scalar_or_array((1.0 - k) / d)
    if family == "log":
        if not (is_real_number(x) and np.isfinite(x) and x > 0):
            raise ValueError(f"florea_x: expected a finite number > 0, got {x!r}")
        big_l = math.log((1.0 + x) / x)
        beta = np.log((1.0 + x) / (k + x)) / big_l
        alpha = (k * math.log(1.0 + x) + (1.0 - k) * np.log(k + x) - math.log(x)) / big_l
        return _scalar_or_array(alpha), _scalar_or_array(beta)
    raise ValueError(f"florea_weights: expected 'rational' or 'log', got {family!r}")


_OPTIONS = {
    "conjunctive": {"method"},
    "dempster": {"method", "on_total_conflict"},
    "disjunctive": {"method"},
    "yager": {"method"},
    "dubois_prade": {"method"},
    "florea": {"method", "florea_weights", "florea_x"},
    "pcr6": {"method"},
    "mean": {"method", "weights"},
    "cautious": {"on_dogmatic", "dogmatic_discount"},
    "normalized_cautious": {"on_dogmatic", "dogmatic_discount"},
}


def _outer(focals: list[np.ndarray], masses: list[np.ndarray], need_union: bool, need_each: bool):
    """Products of the sources' focal sets for rows (B, F_i) → terms (B, T), T = ∏ F_i.

    Computed with the batch axis innermost ((F_1, …, F_s, B) broadcasting, fast for small
    F_i), then transposed once to rows (B, T) for the per-row merge.
    """
    s = len(focals)
    rows = focals[0].shape[0]
    inter = union = prod = None
    each, each_focal = [], []
    for i, (f, m) in enumerate(zip(focals, masses, strict=True)):
        shape = [1] * s + [rows]
        shape[i] = f.shape[1]
        fi = np.ascontiguousarray(f.T).reshape(shape)
        mi = np.ascontiguousarray(m.T).reshape(shape)
        if inter is None:
            inter, prod = fi, mi
            union = fi if need_union else None
        else:
            inter = inter & fi
            prod = prod * mi
            if need_union:
                union = union | fi
        if need_each:
            each.append(mi)
            each_focal.append(fi)
    full = (*(f.shape[1] for f in focals), rows)

    def rows_major(x):
        return np.ascontiguousarray(np.broadcast_to(x, full).reshape(-1, rows).T)

    inter, prod = rows_major(inter), rows_major(prod)
    if need_union:
        union = rows_major(union)
    return inter, union, prod, [rows_major(e) for e in each], [rows_major(e) for e in each_focal]


def _row_sum(x: np.ndarray) -> np.ndarray:
    """Sum over the last axis of a float (B, T) array (a matrix-vector product: faster
    than ``x.sum(axis=1)`` for short rows)."""
    return x @ np.ones(x.shape[1])


def _fold_terms(focals: list[np.ndarray], masses: list[np.ndarray], op) -> tuple:
    """Terms of the last step of folding ``op`` (bitwise AND / OR) over the sources.

    The conjunctive and disjunctive rules are associative. Up to ``_FOLD_ABOVE`` products
    per row (the thesis workload: 2–3 cameras × 2–3 focal sets) all products are formed at
    once; beyond, the sources are combined one after the other with equal focal sets merged
    after each step, so the terms per row stay bounded by (distinct sets so far) × F_i
    instead of ∏ F_i. The last step is returned unmerged, (focal, mass) of shape
    (B, T_last), for the caller to adjust.
    """
    if math.prod(f.shape[1] for f in focals) <= _FOLD_ABOVE:  # few terms: all at once
        inter, union, prod, _, _ = _outer(focals, masses, op is np.bitwise_or, False)
        return (union if op is np.bitwise_or else inter), prod
    f, m = focals[0], masses[0]
    for i in range(1, len(focals)):
        inter, union, tm, _, _ = _outer([f, focals[i]], [m, masses[i]], op is np.bitwise_or, False)
        tf = union if op is np.bitwise_or else inter
        f, m = _aggregate(tf, tm) if i < len(focals) - 1 else (tf, tm)
    return f, m


def _terms_per_row(rule: str, widths: list[int], n_labels: int) -> int:
    """Upper bound of the terms per row one chunk holds (sets the chunk size)."""
    if rule == "mean":
        return sum(widths)
    if rule in ("dubois_prade", "pcr6"):
        return math.prod(widths) * (1 + len(widths) if rule == "pcr6" else 1)
    if math.prod(widths) <= _FOLD_ABOVE:
        return math.prod(widths) * (2 if rule == "florea" else 1)
    distinct, most = widths[0], widths[0]
    for w in widths[1:]:
        most = max(most, distinct * w)
        distinct = min(distinct * w, 1 << n_labels)
    return most * (2 if rule == "florea" else 1)


def _combine_chunk(rule: str, focals, masses, omega: int, opts: dict):
    """Combine one chunk of rows; returns merged (focal, mass) and the total-conflict rows."""
    s = len(focals)
    if rule == "mean":
        w = opts["weights"]
        focal = np.concatenate(focals, axis=1)
        mass = np.concatenate([m * wi for m, wi in zip(masses, w, strict=True)], axis=1)
        return (*_aggregate(focal, mass), None)
    if rule == "disjunctive":
        return (*_aggregate(*_fold_terms(focals, masses, np.bitwise_or)), None)
    few = math.prod(f.shape[1] for f in focals) <= _FOLD_ABOVE
    union_mass = None
    if rule == "florea" and few:  # one enumeration gives both m∩ and m∪ terms
        inter, union, prod, _, _ = _outer(focals, masses, True, False)
        union_mass = prod
    elif rule in ("conjunctive", "yager", "dempster", "florea"):
        # associative parts: fold source by source, merging equal sets in between
        inter, prod = _fold_terms(focals, masses, np.bitwise_and)
    else:  # dubois_prade, pcr6: every product of focal sets of all the sources at once
        inter, union, prod, each, each_focal = _outer(
            focals, masses, rule == "dubois_prade", rule == "pcr6"
        )
    if rule == "conjunctive":
        return (*_aggregate(inter, prod), None)
    empty = inter == 0
    if rule == "yager":
        return (*_aggregate(np.where(empty, np.uint32(omega), inter), prod), None)
    if rule == "dubois_prade":
        return (*_aggregate(np.where(empty, union, inter), prod), None)
    if rule == "dempster":
        kept = np.where(empty, 0.0, prod)
        total = _row_sum(kept)
        bad = total <= 0.0
        focal, mass = _aggregate(inter, kept)
        mass /= np.where(bad, 1.0, total)[:, None]
        if bad.any() and opts["on_total_conflict"] == "vacuous":
            focal[bad] = 0
            focal[bad, 0] = omega
            mass[bad, 0] = 1.0
        return focal, mass, bad
    if rule == "florea":
        k = _row_sum(np.where(empty, prod, 0.0))
        np.clip(k, 0.0, 1.0, out=k)
        alpha, beta = florea_weights(k, opts["florea_weights"], opts["florea_x"])
        alpha, beta = np.asarray(alpha)[:, None], np.asarray(beta)[:, None]
        if union_mass is None:
            union, union_mass = _fold_terms(focals, masses, np.bitwise_or)
        focal = np.concatenate([inter, union], axis=1)
        mass = np.concatenate([np.where(empty, 0.0, prod) * beta, union_mass * alpha], axis=1)
        return (*_aggregate(focal, mass), None)
    if rule == "pcr6":
        # conflicting term (X_1..X_s), masses a_i, product p: X_i receives p·a_i / Σ_j a_j
        denom = each[0].copy()
        for e in each[1:]:
            denom += e
        share = np.where(empty, prod, 0.0) / np.where(denom > 0, denom, 1.0)
        focal_parts = [np.where(empty, np.uint32(0), inter)]
        mass_parts = [np.where(empty, 0.0, prod)]
        for i in range(s):
            focal_parts.append(each_focal[i])
            mass_parts.append(share * each[i])
        focal, mass = np.concatenate(focal_parts, axis=1), np.concatenate(mass_parts, axis=1)
        return (*_aggregate(focal, mass), None)
    raise AssertionError(rule)  # pragma: no cover


def _combine_dense(rule: str, dense: list[np.ndarray], omega: int, opts: dict):
    """Dense combination of rows (B, 2**n) → dense masses (B, 2**n), total-conflict rows."""
    if rule == "mean":
        return sum(d * w for d, w in zip(dense, opts["weights"], strict=True)), None
    q = None
    if rule != "disjunctive":
        for d in dense:
            qi = superset_sum(d)
            q = qi if q is None else q * qi
        conj = superset_mobius(q)
    if rule in ("disjunctive", "florea"):
        b = None
        for d in dense:
            bi = subset_sum(d)
            b = bi if b is None else b * bi
        disj = subset_mobius(b)
    if rule == "conjunctive":
        return conj, None
    if rule == "disjunctive":
        return disj, None
    k = conj[:, 0].copy()
    conj[:, 0] = 0.0
    if rule == "yager":
        conj[:, omega] += k
        return conj, None
    if rule == "florea":
        alpha, beta = florea_weights(np.clip(k, 0, 1), opts["florea_weights"], opts["florea_x"])
        return np.asarray(beta)[:, None] * conj + np.asarray(alpha)[:, None] * disj, None
    # dempster
    total = conj.sum(axis=1)
    bad = total <= 1e-15
    conj /= np.where(bad, 1.0, total)[:, None]
    if opts["on_total_conflict"] == "vacuous":
        conj[bad] = 0.0
        conj[bad, omega] = 1.0
    return conj, bad


def _parse_options(rule: str, n_sources: int, options: dict) -> dict:
    allowed = _OPTIONS[rule]
    unknown = sorted(set(options) - allowed)
    if unknown:
        raise TypeError(
            f"combine: unknown option(s) {unknown} for rule {rule!r}; "
            f"allowed: {sorted(allowed) or 'none'}"
        )
    opts = {
        "method": options.get("method", "sparse"),
        "on_total_conflict": options.get("on_total_conflict", "raise"),
        "florea_weights": options.get("florea_weights", "rational"),
        "florea_x": options.get("florea_x", 0.9),
    }
    if opts["method"] not in ("sparse", "dense"):
        raise ValueError(f"method: expected 'sparse' or 'dense', got {opts['method']!r}")
    if opts["on_total_conflict"] not in ("raise", "vacuous"):
        raise ValueError(
            f"on_total_conflict: expected 'raise' or 'vacuous', got {opts['on_total_conflict']!r}"
        )
    if opts["florea_weights"] not in ("rational", "log"):
        raise ValueError(
            f"florea_weights: expected 'rational' or 'log', got {opts['florea_weights']!r}"
        )
    if rule == "florea" and opts["florea_weights"] == "log":
        florea_weights(0.5, "log", opts["florea_x"])  # validates x
    weights = options.get("weights")
    if weights is None:
        w = np.full(n_sources, 1.0 / n_sources)
    else:
        w = np.asarray(weights, dtype=np.float64)
        if w.shape != (n_sources,):
            raise ValueError(
                f"weights: expected {n_sources} weights (one per source), got shape {w.shape}"
            )
        if not np.all(np.isfinite(w)) or (w < 0).any() or w.sum() <= 0:
            raise ValueError(f"weights: expected finite non-negative weights, got {w.tolist()}")
        w = w / w.sum()
    opts["weights"] = w.tolist()
    return opts


def combine(masses: Sequence[MassFunction], rule: str = "dempster", **options) -> MassFunction:
    """Combine several sources (mass functions on one frame) with one rule.

    All sources are combined at once (not pairwise), which matters for the
    non-associative rules (Yager, Dubois–Prade, Florea, PCR6, mean). Batch shapes
    broadcast: a source of batch shape ``()`` combines with every element of another.

    With ``T`` the product of the sources' focal-set counts, the sparse method enumerates
    the ``T`` products per row; for each product term (X_1, …, X_s) with masses a_i,
    p = ∏ a_i, I = ∩ X_i, U = ∪ X_i:

    ``conjunctive``
        m(A) = Σ_{I=A} p (unnormalised, keeps m(∅) = k, the conflict) [Smets1990]_.
    ``dempster``
        m(A) = Σ_{I=A} p / (1 − k) for A ≠ ∅, m(∅) = 0 [Shafer1976]_ — the thesis's rule
        (§3.3.1). Total conflict (k = 1) raises :class:`TotalConflictError` unless
        ``on_total_conflict="vacuous"`` (docs/design.md §4.9).
    ``disjunctive``
        m(A) = Σ_{U=A} p [Smets1990]_.
    ``yager``
        conjunctive, then k moved to Ω [Yager1987]_.
    ``dubois_prade``
        each term goes to I if I ≠ ∅, else to U [DuboisPrade1988]_. Exact Dubois–Prade
        for 2 sources; for n sources this is the n-source form written in
        [SmarandacheDezert2004]_ (vol. 1), which gives every totally conflicting term to
        the union of all its focal sets. Our choice: the refinement that, for n ≥ 3, gives
        a term to the union of the intersections of maximal consistent subsets of sources
        is not implemented.
    ``florea``
        m(A) = β(k)·m∩(A) + α(k)·m∪(A) for A ≠ ∅ with k the conflict of all sources at
        once [Florea2009]_ (docs/design.md §4.8); weights from :func:`florea_weights`
        (``florea_weights="rational"`` (default) or ``"log"`` with ``florea_x``). If the
        inputs have m(∅) > 0, the disjunctive part keeps α·m∪(∅) on ∅, so Σm = 1 always.
    ``pcr6``
        conjunctive on non-empty intersections; each conflicting term's p is shared out
        to its focal sets, X_i receiving p·a_i / Σ_j a_j [MartinOsswald2006]_.
    ``mean``
        Σ_i w_i m_i with ``weights`` (default equal; normalised to sum 1).
    ``cautious``
        Denœux's cautious rule for sources that need not be distinct [Denoeux2008]_: each
        source's canonical conjunctive weights (:func:`conjunctive_weights`), their minimum
        for every A ⊊ Ω, recombined conjunctively (unnormalised: m(∅) may be > 0, like
        ``conjunctive``). Commutative, associative and idempotent (m ⊘ m = m). Defined for
        nondogmatic masses (m(Ω) > 0) only: a dogmatic source raises
        :class:`DogmaticMassError` unless ``on_dogmatic="discount"``, which Shafer-discounts
        each dogmatic mass by the reliability ``1 − dogmatic_discount`` (default 1e-6)
        first (docs/design.md §4.28).
    ``normalized_cautious``
        ``cautious``, then Dempster's normalisation — Denœux's normalised cautious rule
        ⊘* (the same max-BetP decisions as ``cautious``; never total conflict, since the
        result keeps m(Ω) > 0).

    Parameters
    ----------
    masses : sequence of MassFunction
        One or more sources on the same frame.
    rule : str
        One of :data:`RULES`.
    **options
        ``method`` ("sparse" (default) or "dense": commonality/implicability products and
        Möbius inverses, for conjunctive, dempster, disjunctive, yager, florea, mean);
        ``on_total_conflict`` (dempster); ``florea_weights``, ``florea_x`` (florea);
        ``weights`` (mean); ``on_dogmatic`` ("raise" (default) or "discount") and
        ``dogmatic_discount`` (cautious, normalized_cautious: always computed through the
        commonalities, on the coarsest frame the sources' focal sets allow).

    Returns
    -------
    MassFunction
        Batch shape = broadcast of the sources' batch shapes; canonical form (equal focal
        sets merged, sorted by bitmask, zero masses dropped).

    Raises
    ------
    TotalConflictError
        dempster with k = 1 in some batch element (message names how many and the first).
    DogmaticMassError
        cautious, normalized_cautious: a source with m(Ω) = 0 (message names the source,
        how many batch elements and the first), unless ``on_dogmatic="discount"``.
    ValueError, TypeError
        unknown rule or option, frames differ, batch shapes do not broadcast.
    """
    if rule not in RULES:
        raise ValueError(f"rule: expected one of {list(RULES)}, got {rule!r}")
    sources, shape = _sources(masses)
    opts = _parse_options(rule, len(sources), options)
    if rule in _CAUTIOUS_RULES:  # the rules for non-distinct sources: their own block below
        return _combine_cautious(rule, sources, shape, options)
    frame = sources[0].frame
    rows = math.prod(shape)
    # explicit widths: reshape(rows, -1) cannot infer a width when the batch is empty
    focals = [
        np.broadcast_to(s.focal, (*shape, s.n_focal)).reshape(rows, s.n_focal) for s in sources
    ]
    mass_arrays = [
        np.broadcast_to(s.mass, (*shape, s.n_focal)).reshape(rows, s.n_focal) for s in sources
    ]
    parts, pending = [], []  # blocks of merged chunk results; chunk results not merged yet

    def collect(focal: np.ndarray, mass: np.ndarray) -> None:
        pending.append((focal, mass))
        if sum(f.nbytes + m.nbytes for f, m in pending) >= _BLOCK_BYTES:
            parts.append(_pad_concat(pending))  # empties pending

    bad_rows = []
    if opts["method"] == "dense":
        if rule not in _DENSE_RULES:
            raise ValueError(
                f"method='dense' is available for {list(_DENSE_RULES)}, not for rule {rule!r}"
            )
        size = 1 << frame.n
        step = _rows_per_chunk(size * (len(sources) + 2))
        for a in range(0, rows, step):
            dense = [
                MassFunction(frame, f[a : a + step], m[a : a + step], validate=False).to_dense()
                for f, m in zip(focals, mass_arrays, strict=True)
            ]
            d, bad = _combine_dense(rule, dense, frame.omega, opts)
            d = np.where(np.abs(d) <= 1e-13, 0.0, d)
            out = _from_dense_masses(frame, d, validate=False)
            collect(out.focal, out.mass)
            if bad is not None:
                bad_rows.append(bad)
    else:
        widths = [s.n_focal for s in sources]
        terms = _terms_per_row(rule, widths, frame.n)
        if rule in _ENUMERATING_RULES and terms > MAX_TERMS_PER_ROW:
            count = f"{terms:,}" if terms < 10**12 else f"about 10^{len(str(terms)) - 1}"
            raise CombinationSizeError(
                f"{rule}: {len(sources)} sources with {widths} focal slots would enumerate "
                f"{count} products of focal sets per mass function, above the limit of "
                f"{MAX_TERMS_PER_ROW} (the count multiplies with every source). Combine fewer "
                "sources at once, call .simplify() on the sources to drop padded slots, or use "
                "an associative rule (dempster, conjunctive, disjunctive, yager, florea), "
                "which folds the sources one by one."
            )
        step = _rows_per_chunk(terms)
        for a in range(0, rows, step):
            f, m, bad = _combine_chunk(
                rule,
                [x[a : a + step] for x in focals],
                [x[a : a + step] for x in mass_arrays],
                frame.omega,
                opts,
            )
            collect(f, m)
            if bad is not None:
                bad_rows.append(bad)
    if pending:
        parts.append(_pad_concat(pending))
    if rows == 0:
        parts = [(np.zeros((0, 1), np.uint32), np.zeros((0, 1)))]
    if bad_rows and opts["on_total_conflict"] == "raise":
        bad = np.concatenate(bad_rows).reshape(shape)
        if bad.any():
            raise TotalConflictError(
                f"dempster: total conflict (k = 1) in {int(bad.sum())} of {rows} batch "
                f"element(s), first at batch index {_first_index(bad)}; the sources share no "
                "possible label there. Pass on_total_conflict='vacuous' to get the vacuous "
                "mass instead, or use another rule (yager, dubois_prade, florea, pcr6)"
            )
    focal, mass = _pad_concat(parts)
    width = focal.shape[1]
    return MassFunction(
        frame, focal.reshape((*shape, width)), mass.reshape((*shape, width)), validate=False
    )


def normalize(m: MassFunction, *, on_total_conflict: str = "raise") -> MassFunction:
    """Dempster's normalisation of one batch: m(A)/(1 − m(∅)) for A ≠ ∅, m(∅) = 0.

    Same as ``combine([m], rule="dempster")``; m(∅) = 1 raises TotalConflictError unless
    ``on_total_conflict="vacuous"``.
    """
    if not isinstance(m, MassFunction):
        raise TypeError(f"m: expected a MassFunction, got {type(m).__name__}")
    return combine([m], rule="dempster", on_total_conflict=on_total_conflict)


def conflict(masses: Sequence[MassFunction]) -> Any:
    """Conflict k: the conjunctive mass of ∅ of all sources combined at once.

    k = Σ_{X_1 ∩ … ∩ X_s = ∅} ∏ m_i(X_i). Shape = broadcast batch shape (a numpy scalar
    for batch shape ()). One source gives its own m(∅).
    """
    sources, shape = _sources(masses)
    rows = math.prod(shape)
    # explicit widths: reshape(rows, -1) cannot infer a width when the batch is empty
    focals = [
        np.broadcast_to(s.focal, (*shape, s.n_focal)).reshape(rows, s.n_focal) for s in sources
    ]
    mass_arrays = [
        np.broadcast_to(s.mass, (*shape, s.n_focal)).reshape(rows, s.n_focal) for s in sources
    ]
    # folded like the conjunctive rule (associative), so that many sources stay bounded
    widths = [s.n_focal for s in sources]
    step = _rows_per_chunk(_terms_per_row("conjunctive", widths, sources[0].frame.n))
    out = np.empty(rows)
    for a in range(0, rows, step):
        inter, prod = _fold_terms(
            [x[a : a + step] for x in focals],
            [x[a : a + step] for x in mass_arrays],
            np.bitwise_and,
        )
        out[a : a + step] = _row_sum(np.where(inter == 0, prod, 0.0))
    return _scalar_or_array(out.reshape(shape))


# --------------------------------------------------------------------------------------
# discounting
# --------------------------------------------------------------------------------------


def _check_reliability(reliability: Any, what: str = "reliability") -> np.ndarray:
    def expected() -> str:  # built only on failure: the repr of a large array is not free
        return f"{what}: expected a number or an array of numbers in [0, 1], got {reliability!r}"

    if isinstance(reliability, str | bytes):  # "0.5" is not a reliability
        raise TypeError(expected())
    try:
        r = np.asarray(reliability)
    except (TypeError, ValueError):
        raise TypeError(expected()) from None
    if r.dtype == bool or not (
        np.issubdtype(r.dtype, np.floating) or np.issubdtype(r.dtype, np.integer)
    ):
        raise TypeError(expected())
    r = r.astype(np.float64)
    if not np.all(np.isfinite(r)) or (r < 0).any() or (r > 1).any():
        bad = r[~(np.isfinite(r) & (r >= 0) & (r <= 1))]
        raise ValueError(f"{what}: expected values in [0, 1], got {float(bad.ravel()[0])!r}")
    return r


def discount(m: MassFunction | Sequence[MassFunction], reliability: Any) -> Any:
    """Shafer discounting with reliability r [Shafer1976]_ (thesis §3.3.1, "Discounting
    Factor and the Reliability of Sources").

    m'(A) = r·m(A) for A ≠ Ω and m'(Ω) = r·m(Ω) + (1 − r). r = 1 leaves m unchanged,
    r = 0 gives the vacuous mass.

    Parameters
    ----------
    m : MassFunction, or sequence of MassFunction
        One batch, or several sources (then a list is returned).
    reliability : float or array_like in [0, 1]
        For one batch: a scalar, or an array broadcast against the batch shape (one per
        batch element, or e.g. shape (3,) for a batch whose last axis is 3 cameras); the
        result has the broadcast batch shape. For a sequence of sources: a scalar or one
        entry (scalar or array) per source.

    Returns
    -------
    MassFunction or list of MassFunction
    """
    if isinstance(m, list | tuple):
        sources, _ = _sources(m, "m")
        r = reliability
        if isinstance(r, list | tuple) or (isinstance(r, np.ndarray) and r.ndim > 0):
            r = list(r)
            if len(r) != len(sources):
                raise ValueError(
                    f"reliability: expected one entry per source ({len(sources)}), got {len(r)}"
                )
        else:
            r = [r] * len(sources)
        return [discount(s, ri) for s, ri in zip(sources, r, strict=True)]
    if not isinstance(m, MassFunction):
        raise TypeError(f"m: expected a MassFunction, got {type(m).__name__}")
    r = _check_reliability(reliability)
    try:
        shape = np.broadcast_shapes(m.batch_shape, r.shape)
    except ValueError:
        raise ValueError(
            f"reliability: shape {r.shape} does not broadcast with the batch shape {m.batch_shape}"
        ) from None
    omega = m.frame.omega
    f = m.n_focal
    focal = np.broadcast_to(m.focal, (*shape, f))
    r = np.broadcast_to(r, shape)
    mass = np.broadcast_to(m.mass, (*shape, f)) * r[..., None]
    is_omega = focal == omega
    first = is_omega & (np.cumsum(is_omega, axis=-1) == 1)
    has = is_omega.any(axis=-1)
    rest = 1.0 - r
    mass = mass + first * rest[..., None]
    missing = ~has & (rest > 0)
    if missing.any():
        extra_f = np.where(missing, np.uint32(omega), np.uint32(0))[..., None]
        extra_m = np.where(missing, rest, 0.0)[..., None]
        focal = np.concatenate([focal, extra_f.astype(np.uint32)], axis=-1)
        mass = np.concatenate([mass, extra_m], axis=-1)
    else:
        focal = focal.copy()
    return MassFunction(m.frame, focal, mass, validate=False)


# --------------------------------------------------------------------------------------
# pignistic transform and decisions
# --------------------------------------------------------------------------------------


def _pignistic(m: MassFunction, if_empty: str) -> np.ndarray:
    if if_empty not in ("raise", "uniform", "nan"):
        raise ValueError(f"if_empty: expected 'raise', 'uniform' or 'nan', got {if_empty!r}")
    n = m.frame.n
    card = _popcount(m.focal)
    w = m.mass / np.maximum(card, 1)
    w = np.where(card > 0, w, 0.0)
    p = np.empty((*m.batch_shape, n))
    for i in range(n):  # one vectorised pass per label (n ≤ 20), not per mass function
        p[..., i] = np.sum(w * ((m.focal >> np.uint32(i)) & np.uint32(1)), axis=-1)
    denom = np.sum(np.where(card > 0, m.mass, 0.0), axis=-1)
    empty = denom <= 0.0
    if empty.any():
        if if_empty == "raise":
            raise ValueError(
                f"pignistic: m(∅) = 1 at batch index {_first_index(empty)} "
                f"({int(empty.sum())} element(s)); BetP is undefined there. Pass "
                "if_empty='uniform' or 'nan', or combine with Dempster's rule first"
            )
    p /= np.where(empty, 1.0, denom)[..., None]
    if empty.any():
        p[empty] = np.nan if if_empty == "nan" else 1.0 / n
    return p


_CRITERIA = ("pignistic", "belief", "plausibility")


def _singleton_bel_pl(m: MassFunction) -> tuple[np.ndarray, np.ndarray]:
    """bel({ω}) = m({ω}) and pl({ω}) for every label ω: two arrays of shape (..., n)."""
    bits = m.frame.singletons()
    bel = np.stack([np.sum(m.mass * (m.focal == b), axis=-1) for b in bits], axis=-1)
    pl = np.stack([np.sum(m.mass * ((m.focal & b) != 0), axis=-1) for b in bits], axis=-1)
    return bel, pl


def decide_set(m: MassFunction) -> Any:
    """The set-valued decision by interval dominance: the labels no other label dominates.

    Label y dominates label x when bel({y}) > pl({x}): every probability compatible with
    ``m`` gives y more than x. The decision is the set of non-dominated labels,
    {x : pl({x}) ≥ max_y bel({y})}, never empty for a mass with m(∅) < 1. It is a single
    label when one label's belief exceeds every other label's plausibility (a *certain*
    decision), a larger set otherwise (hesitation or ignorance) — the set-valued analogue of
    the single-camera ε decision. Thesis: not available (the thesis decides by maximum
    BetP only); our choice, after [Denoeux2019]_ and [Troffaes2007]_.

    Parameters
    ----------
    m : MassFunction
        Any batch shape; subnormal masses (m(∅) > 0) use the unnormalised bel and pl.

    Returns
    -------
    ndarray of uint32, shape = batch shape (a numpy integer for batch shape ())
        Bitmask of the non-dominated labels; 0 where m(∅) = 1 (nothing to decide on).

    References
    ----------
    .. [Troffaes2007] M. C. M. Troffaes, "Decision making under uncertainty using imprecise
       probabilities", International Journal of Approximate Reasoning 45(1), 17–29, 2007.
    .. [Denoeux2019] T. Denœux, "Decision-making with belief functions: a review",
       International Journal of Approximate Reasoning 109, 87–110, 2019.

    Examples
    --------
    >>> f = Frame(["red", "pink", "blue"])
    >>> m = f.mass({("red",): 0.4, ("red", "pink"): 0.4, f.labels: 0.2})
    >>> f.to_labels(int(decide_set(m)))  # bel(red) = 0.4 ≤ pl(pink) = 0.6; pl(blue) = 0.2
    ('red', 'pink')
    """
    if not isinstance(m, MassFunction):
        raise TypeError(f"m: expected a MassFunction, got {type(m).__name__}")
    bel, pl = _singleton_bel_pl(m)
    best_belief = np.max(bel, axis=-1, keepdims=True)
    # 1e-12: a label whose plausibility equals the best belief up to rounding is kept
    keep = pl >= best_belief - 1e-12
    weights = np.uint32(1) << np.arange(m.frame.n, dtype=np.uint32)
    mask = np.sum(np.where(keep, weights, np.uint32(0)), axis=-1, dtype=np.uint64)
    nothing = np.sum(np.where(m.focal != 0, m.mass, 0.0), axis=-1) <= 0.0
    mask = np.where(nothing, 0, mask).astype(np.uint32)
    return _scalar_or_array(np.asarray(mask.reshape(m.batch_shape)))


def decide(
    m: MassFunction,
    criterion: str = "pignistic",
    reject: float | None = None,
    *,
    ties: str = "first",
) -> Any:
    """Index of the chosen label for every mass function of a batch.

    Parameters
    ----------
    m : MassFunction
    criterion : {"pignistic", "belief", "plausibility"}
        Maximise BetP (the thesis's decision, §3.3.1 and §4.2.5), bel({ω}) = m({ω}), or
        pl({ω}) over the singletons.
    reject : float or None
        Rejection threshold: where the maximal score is below ``reject`` the decision is
        -1 ("no decision"). None: never reject (except below).
    ties : {"first", "reject"}
        When two labels share the maximal score (within 1e-12): ``"first"`` (default)
        takes the first in frame order, ``"reject"`` returns -1 (e.g. the vacuous mass of a
        camera that saw nothing, which should not count as a guess).

    Returns
    -------
    ndarray of int64, shape = batch shape (a numpy integer for batch shape ())
        Index into ``m.frame.labels``, or -1.
        Where m(∅) = 1 (no mass on any label) the decision is -1 for every criterion.
        Thesis: not available for ties, rejection and m(∅) = 1; these are our choices.
    """
    if not isinstance(m, MassFunction):
        raise TypeError(f"m: expected a MassFunction, got {type(m).__name__}")
    if criterion not in _CRITERIA:
        raise ValueError(f"criterion: expected one of {list(_CRITERIA)}, got {criterion!r}")
    if reject is not None:
        if not is_real_number(reject):
            raise TypeError(f"reject: expected a number in [0, 1] or None, got {reject!r}")
        if not 0.0 <= float(reject) <= 1.0:
            raise ValueError(f"reject: expected a threshold in [0, 1], got {reject!r}")
    if ties not in ("first", "reject"):
        raise ValueError(f"ties: expected 'first' or 'reject', got {ties!r}")
    n = m.frame.n
    if criterion == "pignistic":
        scores = _pignistic(m, "uniform")
    else:
        bel, pl = _singleton_bel_pl(m)
        scores = bel if criterion == "belief" else pl
    scores = scores.reshape((*m.batch_shape, n))
    choice = np.argmax(scores, axis=-1).astype(np.int64)
    best = np.max(scores, axis=-1)
    nothing = np.sum(np.where(m.focal != 0, m.mass, 0.0), axis=-1) <= 0.0
    reject_mask = nothing
    if reject is not None:
        reject_mask = reject_mask | (best < float(reject))
    if ties == "reject" and n > 1:
        second = np.partition(scores, n - 2, axis=-1)[..., n - 2]
        reject_mask = reject_mask | (best - second <= 1e-12)
    choice = np.where(reject_mask, -1, choice)
    return _scalar_or_array(np.asarray(choice))


# --------------------------------------------------------------------------------------
# non-distinct sources: canonical decomposition, the cautious rule, contextual discounting
# --------------------------------------------------------------------------------------

_CAUTIOUS_RULES = ("cautious", "normalized_cautious")
_CAUTIOUS_BUDGET = 1 << 20  # dense entries (rows × 2**atoms × arrays) of one cautious chunk
_CAUTIOUS_ZERO = 1e-12  # |mass| at or below this after exp and Möbius is rounding: 0


def _omega_mass(focal: np.ndarray, mass: np.ndarray, omega: int) -> np.ndarray:
    """m(Ω) of each row of padded (focal, mass) arrays of shape (R, F)."""
    return np.sum(np.where(focal == omega, mass, 0.0), axis=-1)


def _dogmatic_check(m: MassFunction, what: str) -> None:
    bad = np.asarray(_omega_mass(m.focal, m.mass, m.frame.omega) <= 0.0)
    if bad.any():
        raise DogmaticMassError(
            f"{what}: m(Ω) = 0 (a dogmatic mass) in {int(bad.sum())} of {bad.size} batch "
            f"element(s), first at batch index {_first_index(bad)}; the conjunctive weights "
            "need m(Ω) > 0. Discount the mass first (discount(m, r) with r < 1)"
        )


def _cautious_options(options: dict) -> tuple[str, float]:
    on = options.get("on_dogmatic", "raise")
    if on not in ("raise", "discount"):
        raise ValueError(f"on_dogmatic: expected 'raise' or 'discount', got {on!r}")
    delta = options.get("dogmatic_discount", 1e-6)
    if not is_real_number(delta) or not 0.0 < float(delta) < 1.0:
        raise ValueError(f"dogmatic_discount: expected a number in (0, 1), got {delta!r}")
    return on, float(delta)


def _label_atoms(
    focals: list[np.ndarray], masses: list[np.ndarray], omega: int
) -> tuple[np.ndarray, np.ndarray]:
    """A partition of Ω into atoms, row by row, such that every focal set is a union of atoms.

    Each label that lies in some focal set other than Ω is an atom of its own, numbered in
    label order; the labels that lie only in Ω, if any, form one last atom.

    Parameters
    ----------
    focals, masses : lists of arrays of shape (R, F_i)
        The sources' rows (entries of mass 0 do not count).
    omega : int
        The bitmask of Ω.

    Returns
    -------
    atom_masks : ndarray of uint32, shape (R, a_max)
        The labels of each atom (0 past a row's last atom).
    n_atoms : ndarray of int64, shape (R,)
    """
    used = np.zeros(focals[0].shape[0], dtype=np.uint32)
    for f, m in zip(focals, masses, strict=True):
        part = np.where((m != 0) & (f != omega), f, np.uint32(0))
        used |= np.bitwise_or.reduce(part, axis=1)
    n_used = _popcount(used)
    rest = np.uint32(omega) & ~used
    n_atoms = n_used + (rest != 0)
    atom_masks = np.zeros((used.size, int(n_atoms.max(initial=1))), dtype=np.uint32)
    left = used.copy()
    for p in range(int(n_used.max(initial=0))):  # the used labels one by one, lowest first
        lowest = left & (np.uint32(0) - left)
        atom_masks[:, p] = lowest
        left ^= lowest
    rows = np.flatnonzero(rest != 0)
    atom_masks[rows, n_used[rows]] = rest[rows]
    return atom_masks, n_atoms


def _to_atoms(
    focal: np.ndarray, atom_masks: np.ndarray, n_atoms: np.ndarray, omega: int
) -> np.ndarray:
    """Fine bitmasks (R, W) → bitmasks over the atoms of :func:`_label_atoms` (R, W), int64.

    A focal set other than Ω holds used labels only (one atom each); Ω is every atom. An entry
    of mass 0 may map anywhere (it adds nothing).
    """
    coarse = np.zeros(focal.shape, dtype=np.int64)
    for p in range(atom_masks.shape[1]):  # one pass per atom (≤ n ≤ 20), not per row
        coarse |= ((focal & atom_masks[:, p, None]) != 0).astype(np.int64) << p
    full = (np.int64(1) << n_atoms) - 1
    return np.where(focal == omega, full[:, None], coarse)


def _from_atoms(coarse: np.ndarray, atom_masks: np.ndarray) -> np.ndarray:
    """Bitmasks over the atoms (R, W) → fine bitmasks (R, W); ``atom_masks`` (R, a)."""
    fine = np.zeros(coarse.shape, dtype=np.uint32)
    for a in range(atom_masks.shape[1]):
        fine |= np.where((coarse >> a) & 1 == 1, atom_masks[:, a, None], np.uint32(0))
    return fine


def _fmt_columns(x: np.ndarray, superset: bool, inverse: bool) -> np.ndarray:
    """The transforms of :func:`superset_sum` and its inverse along axis 0, in place.

    ``x`` has shape (2**a, R): subsets first, the batch innermost, so that each of the ``a``
    passes adds contiguous blocks (the row-major (R, 2**a) layout of :func:`_fmt` makes the
    first passes stride over single entries, slow for short vectors).
    """
    size, rows = x.shape
    a = size.bit_length() - 1
    for i in range(a):
        v = x.reshape(1 << (a - 1 - i), 2, (1 << i) * rows)
        lo, hi = v[:, 0], v[:, 1]
        if superset:
            if inverse:
                lo -= hi
            else:
                lo += hi
        elif inverse:
            hi -= lo
        else:
            hi += lo
    return x


def _cautious_dense(dense: list[np.ndarray], normalized: bool) -> np.ndarray:
    """The cautious rule on dense masses (2**a, R) of nondogmatic sources → dense (2**a, R).

    x = superset-Möbius(ln q) is −ln w on every A ⊊ Ω [Denoeux2008]_ (its entry at Ω is
    ln m(Ω) = Σ ln w). The rule keeps min w, i.e. max x, sets x(Ω) = −Σ_{A⊊Ω} x(A) (so that
    q(∅) = 1) and goes back: q = exp(superset-sum(x)), m = superset-Möbius(q).
    """
    x12 = None
    for d in dense:  # in place: d becomes q, then ln q, then x
        q = _fmt_columns(d, True, False)
        x = _fmt_columns(np.log(q, out=q), True, True)
        x12 = x if x12 is None else np.maximum(x12, x, out=x12)
    x12[-1] = 0.0
    x12[-1] = -x12.sum(axis=0)
    q12 = _fmt_columns(x12, True, False)
    m12 = _fmt_columns(np.exp(q12, out=q12), True, True)
    if normalized:  # Dempster's normalisation; m12(Ω) > 0, so never total conflict
        m12[0] = 0.0
        m12 /= m12.sum(axis=0)
    m12[np.abs(m12) <= _CAUTIOUS_ZERO] = 0.0
    return m12


def _combine_cautious(
    rule: str, sources: list[MassFunction], shape: tuple[int, ...], options: dict
) -> MassFunction:
    """:func:`combine` for ``cautious`` and ``normalized_cautious``.

    Exact and batched: per row, the labels that lie only in Ω are merged into one atom
    (:func:`_label_atoms`), the rule runs on dense vectors of ``2**a`` entries with ``a`` the
    row's number of atoms — rows with the same ``a`` together, subsets-major
    (:func:`_fmt_columns`) — and the result is mapped back to the labels. This is exact:
    the conjunctive weights of a mass are ≠ 1 only on intersections of its focal sets (the
    Möbius inverse of a function of the closure c(B) = ∩{F ⊇ B} vanishes off the closed
    sets), which are unions of atoms, and the minimum of the weights and their conjunctive
    recombination stay there. Two thesis cameras need a ≤ 5 instead of 9 labels, three
    a ≤ 7.
    """
    on, delta = _cautious_options(options)
    frame = sources[0].frame
    omega = frame.omega
    rows = math.prod(shape)
    focals, masses = [], []
    for i, s in enumerate(sources):
        f = np.broadcast_to(s.focal, (*shape, s.n_focal)).reshape(rows, s.n_focal)
        m = np.broadcast_to(s.mass, (*shape, s.n_focal)).reshape(rows, s.n_focal)
        dogmatic = _omega_mass(f, m, omega) <= 0.0
        if dogmatic.any():
            if on == "raise":
                raise DogmaticMassError(
                    f"{rule}: source {i} is dogmatic (m(Ω) = 0) in {int(dogmatic.sum())} of "
                    f"{rows} batch element(s), first at batch index "
                    f"{_first_index(dogmatic.reshape(shape))}; the cautious rule needs "
                    "m(Ω) > 0. Discount the sources first (discount(m, r) with r < 1), or pass "
                    "on_dogmatic='discount' to discount the dogmatic ones by dogmatic_discount"
                )
            fixed = discount(
                MassFunction(frame, f, m, validate=False), np.where(dogmatic, 1.0 - delta, 1.0)
            )
            f, m = fixed.focal, fixed.mass
        focals.append(np.ascontiguousarray(f))
        masses.append(np.ascontiguousarray(m))
    if rows == 0:
        empty = np.zeros((*shape, 1))
        return MassFunction(frame, empty.astype(np.uint32), empty, validate=False)
    atom_masks, n_atoms = _label_atoms(focals, masses, omega)
    coarse = [_to_atoms(f, atom_masks, n_atoms, omega) for f in focals]
    width = 1
    parts: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    for a in np.unique(n_atoms).tolist():
        group = np.flatnonzero(n_atoms == a)
        size = 1 << a
        step = max(1, _CAUTIOUS_BUDGET // (size * (len(sources) + 3)))
        for start in range(0, group.size, step):
            idx = group[start : start + step]
            r = idx.size
            column = np.arange(r, dtype=np.int64)[:, None]
            dense = [
                np.bincount(
                    (c[idx] * r + column).ravel(), weights=m[idx].ravel(), minlength=size * r
                ).reshape(size, r)
                for c, m in zip(coarse, masses, strict=True)
            ]
            m12 = _cautious_dense(dense, rule == "normalized_cautious")
            # sparse rows straight from the (2**a, r) layout, focal sets in increasing order
            nonzero = m12 != 0.0
            position = np.cumsum(nonzero, axis=0) - 1
            subset, row = np.nonzero(nonzero)
            w = max(int(nonzero.sum(axis=0).max(initial=0)), 1)
            f = np.zeros((r, w), dtype=np.int64)
            m = np.zeros((r, w))
            f[row, position[subset, row]] = subset
            m[row, position[subset, row]] = m12[subset, row]
            parts.append((idx, _from_atoms(f, atom_masks[idx, :a]), m))
            width = max(width, w)
    # The atoms keep the labels' order and the labels outside them lie in Ω alone, so the
    # rows are already in increasing bitmask order (canonical), without duplicates.
    focal = np.zeros((rows, width), dtype=np.uint32)
    mass = np.zeros((rows, width))
    for idx, f, m in parts:
        focal[idx, : f.shape[1]] = f
        mass[idx, : m.shape[1]] = m
    return MassFunction(
        frame, focal.reshape((*shape, width)), mass.reshape((*shape, width)), validate=False
    )


def conjunctive_weights(m: MassFunction) -> np.ndarray:
    """Canonical conjunctive weights w(A), A ⊊ Ω, of nondogmatic masses [Denoeux2008]_.

    m = ∩_{A ⊊ Ω} A^{w(A)}, where A^w is the (generalised) simple mass m(A) = 1 − w,
    m(Ω) = w, and ln w(A) = −Σ_{B ⊇ A} (−1)^{|B|−|A|} ln q(B). A separable mass has every
    w ≤ 1; a weight above 1 marks a mass that is not separable. w(A) = 1 wherever A is not
    an intersection of focal sets.

    Parameters
    ----------
    m : MassFunction
        Any batch shape, m(Ω) > 0 everywhere; dense over ``2**n`` subsets.

    Returns
    -------
    ndarray of float64, shape (..., 2**n − 1)
        Index = bitmask of A (binary order); Ω, the last bitmask, has no weight.

    Raises
    ------
    DogmaticMassError
        m(Ω) = 0 somewhere.

    Examples
    --------
    >>> f = Frame(["a", "b", "c"])
    >>> w = conjunctive_weights(f.mass({"a": 0.6, f.labels: 0.4}))
    >>> float(w[f.to_mask("a")]), float(w[f.to_mask(("a", "b"))])
    (0.4, 1.0)
    """
    if not isinstance(m, MassFunction):
        raise TypeError(f"m: expected a MassFunction, got {type(m).__name__}")
    _dogmatic_check(m, "conjunctive_weights")
    x = superset_mobius(np.log(m.to_dense("commonality")))
    return np.exp(-x[..., :-1])


def from_conjunctive_weights(frame: Frame, weights: Any) -> MassFunction:
    """The mass ∩_{A ⊊ Ω} A^{w(A)} of conjunctive weights (inverse of :func:`conjunctive_weights`).

    Parameters
    ----------
    frame : Frame
    weights : array_like, shape (..., 2**n − 1)
        w(A) > 0 for every A ⊊ Ω in binary order (1 = no evidence on A).

    Returns
    -------
    MassFunction
        Validated: weights that are no mass function's (a negative mass) raise ValueError.

    Examples
    --------
    >>> f = Frame(["a", "b"])
    >>> w = np.ones(3)
    >>> w[f.to_mask("a")] = 0.4
    >>> from_conjunctive_weights(f, w)
    MassFunction({('a',): 0.6, Ω: 0.4})
    """
    if not isinstance(frame, Frame):
        raise TypeError(f"frame: expected a Frame, got {type(frame).__name__}")
    w = np.asarray(weights, dtype=np.float64)
    size = (1 << frame.n) - 1
    if w.ndim == 0 or w.shape[-1] != size:
        raise ValueError(
            f"weights: expected shape (..., {size}) for a frame of {frame.n} labels (every "
            f"A ⊊ Ω), got {w.shape}"
        )
    if not np.all(np.isfinite(w)) or (w <= 0).any():
        raise ValueError("weights: expected finite weights > 0")
    x = np.concatenate([-np.log(w), np.zeros((*w.shape[:-1], 1))], axis=-1)
    x[..., -1] = -x.sum(axis=-1)
    m = superset_mobius(np.exp(superset_sum(x)))
    return _from_dense_masses(frame, np.where(np.abs(m) <= _CAUTIOUS_ZERO, 0.0, m), True)


def contextual_discount(m: MassFunction, reliability: Any) -> MassFunction:
    """Contextual discounting with one reliability per label [Mercier2008]_.

    The source is reliable with degree β_k when the truth is ω_k: with discount rates
    α_k = 1 − β_k, m' = m ∪ m_1 ∪ … ∪ m_n (disjunctive rule) where m_k(∅) = β_k and
    m_k({ω_k}) = α_k. In implicabilities, b'(A) = b(A)·∏_{k ∉ A} β_k, computed densely
    (``2**n`` entries per mass function); the contour becomes
    pl'({ω_k}) = 1 − β_k·(1 − pl({ω_k})). Equal β_k = r give the contour of Shafer's discount
    by r (:func:`discount`) but not its mass (a focal set B grows into B ∪ C, C a random set
    of the other labels, instead of into Ω). Thesis: not available (the thesis discounts each
    camera by one number, §3.3.1); an extension (docs/design.md §4.29).

    Parameters
    ----------
    m : MassFunction
        Any batch shape.
    reliability : array_like in [0, 1], shape (..., n)
        β_k in frame order; leading dimensions broadcast against the batch shape.

    Returns
    -------
    MassFunction
        The broadcast batch shape.

    Examples
    --------
    >>> f = Frame(["a", "b"])
    >>> contextual_discount(f.mass({"a": 1.0}), [1.0, 0.5])  # half reliable when the truth is b
    MassFunction({('a',): 0.5, Ω: 0.5})
    >>> contextual_discount(f.mass({"a": 1.0}), [0.5, 1.0])  # it never excludes a: unchanged
    MassFunction({('a',): 1})
    """
    if not isinstance(m, MassFunction):
        raise TypeError(f"m: expected a MassFunction, got {type(m).__name__}")
    n = m.frame.n
    beta = _check_reliability(reliability)
    if beta.ndim == 0 or beta.shape[-1] != n:
        raise ValueError(
            f"reliability: expected shape (..., {n}), one reliability per label in frame "
            f"order, got {beta.shape}"
        )
    try:
        shape = np.broadcast_shapes(m.batch_shape, beta.shape[:-1])
    except ValueError:
        raise ValueError(
            f"reliability: leading shape {beta.shape[:-1]} does not broadcast with the batch "
            f"shape {m.batch_shape}"
        ) from None
    beta = np.broadcast_to(beta, (*shape, n))
    b = m.broadcast_to(shape).to_dense("implicability")
    factor = np.ones_like(b)
    for k in range(n):  # one pass per label (n ≤ 20): ∏ β_k over the labels outside A
        view = factor.reshape((*shape, 1 << (n - 1 - k), 2, 1 << k))
        view[..., 0, :] *= beta[..., k, None, None]
    out = subset_mobius(b * factor)
    return _from_dense_masses(m.frame, np.where(np.abs(out) <= 1e-13, 0.0, out), False)
