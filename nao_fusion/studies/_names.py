"""One check for the arguments of the studies that are sequences of names (cameras, voices,
rules, spaces, colour terms).

A bare string is refused: Python would read it as its letters, so ``terms="red"`` would run
the colours "r", "e" and "d" and ``set_label("nao")`` name the set "n+a+o".
"""

from __future__ import annotations

from collections.abc import Iterable


def checked_names(
    values,
    name: str,
    allowed: Iterable[str] | None = None,
    *,
    empty_ok: bool = False,
    distinct: bool = False,
) -> tuple[str, ...]:
    """``values`` as a tuple of non-blank strings, each in ``allowed`` if given.

    Parameters
    ----------
    values : sequence of str
        The names; not a bare string.
    name : str
        The argument's name, for the message.
    allowed : iterable of str, optional
        The names accepted.
    empty_ok : bool
        Accept no name at all (e.g. ``rules=()``: masses without a fusion).
    distinct : bool
        Refuse a name given twice (e.g. a camera fused with itself would count its evidence
        twice).

    Raises
    ------
    ValueError
        ``values`` is a string, not a sequence of non-blank strings, empty (unless
        ``empty_ok``), holds a name outside ``allowed``, or (``distinct``) a name twice; the
        message names ``name``.
    """
    if isinstance(values, str):
        raise ValueError(
            f"{name}: expected a sequence of names, got the string {values!r} "
            f"(one name is ({values!r},))"
        )
    try:
        out = tuple(values)
    except TypeError:
        out = None
    if (
        out is None
        or (not out and not empty_ok)
        or not all(isinstance(v, str) and v.strip() for v in out)
    ):
        raise ValueError(f"{name}: expected a non-empty sequence of names, got {values!r}")
    if allowed is not None:
        allowed = tuple(allowed)
        bad = [v for v in out if v not in allowed]
        if bad:
            raise ValueError(f"{name}: expected names among {allowed}, got {bad}")
    if distinct and len(set(out)) != len(out):
        raise ValueError(f"{name}: expected distinct {name}, got {out}")
    return out
