"""nao_fusion.studies._names.checked_names: the one check of name sequences in the studies."""

from __future__ import annotations

import pytest

from nao_fusion.studies._names import checked_names


def test_a_sequence_of_names_comes_back_as_a_tuple():
    assert checked_names(["nao", "ip"], "cameras") == ("nao", "ip")
    assert checked_names((), "rules", empty_ok=True) == ()
    assert checked_names(("red",), "terms", allowed=("red", "blue")) == ("red",)


@pytest.mark.parametrize(
    ("values", "kwargs", "match"),
    [
        ("nao", {}, r"cameras: expected a sequence of names, got the string 'nao' \(one name is"),
        ((), {}, "cameras: expected a non-empty sequence of names"),
        (("nao", 3), {}, "non-empty sequence of names"),
        (("nao", " "), {}, "non-empty sequence of names"),
        (5, {}, "non-empty sequence of names"),
        (("nao", "kinect"), {"allowed": ("nao", "ip")}, r"among \('nao', 'ip'\), got \['kinect'\]"),
    ],
)
def test_what_is_not_a_sequence_of_names_is_named(values, kwargs, match):
    with pytest.raises(ValueError, match=match):
        checked_names(values, "cameras", **kwargs)
