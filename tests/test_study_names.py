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
        (("nao", "ip", "nao"), {"distinct": True}, r"cameras: expected distinct cameras, got \("),
    ],
)
def test_what_is_not_a_sequence_of_names_is_named(values, kwargs, match):
    with pytest.raises(ValueError, match=match):
        checked_names(values, "cameras", **kwargs)


def test_a_name_given_twice_is_refused_only_where_names_must_be_distinct():
    assert checked_names(("nao", "nao"), "cameras") == ("nao", "nao")
    with pytest.raises(ValueError, match="distinct"):
        checked_names(("nao", "nao"), "cameras", distinct=True)


def test_a_setting_names_a_camera_given_twice():
    from nao_fusion.studies.fusion_settings import Setting

    with pytest.raises(ValueError, match="cameras: expected distinct cameras"):
        Setting(("nao", "ip", "nao"))
    with pytest.raises(TypeError, match="cameras: expected a non-empty tuple"):
        Setting("nao")
