"""Tests of nao_fusion.data.naming: head-noun rule, labelled set, manifest checksum, split, Munsell."""

import hashlib
import tomllib

import numpy as np
import pytest

from nao_fusion.core import colours
from nao_fusion.data import naming


@pytest.mark.parametrize(
    ("name", "term"),
    [
        ("dark red", "red"),
        ("burnt orange", "orange"),
        ("greenish blue", "blue"),
        ("purplish", "purple"),
        ("blue with a hint of purple", "blue"),
        ("green/yellow", None),
        ("grey", None),
        ("teal", None),
        ("darkgreen", None),
        ("Light Pink", "pink"),
    ],
)
def test_head_term(name, term):
    assert naming.head_term(name) == term


def test_head_term_type_error():
    with pytest.raises(TypeError, match="name: expected a str"):
        naming.head_term(3)


def test_labelled_set_content():
    df = naming.xkcd_labelled()
    assert set(df["colour"]) == set(colours.COLOURS)
    assert df["name"].is_unique and len(df) > 500
    assert df.loc[df["name"] == "burnt orange", "colour"].item() == "orange"
    np.testing.assert_array_equal(
        df["truth"].to_numpy(), [colours.colour_index(c) for c in df["colour"]]
    )
    assert naming.rgb_array(df).dtype == np.uint8


def test_manifest_checksum_matches_data():
    stored = tomllib.loads(naming.MANIFEST_PATH.read_text())
    digest = hashlib.sha256(naming.canonical_csv()).hexdigest()
    assert stored["outputs"]["xkcd_labelled.csv"] == f"sha256:{digest}"
    assert stored["counts"] == {
        t: int(n) for t, n in naming.xkcd_labelled()["colour"].value_counts().items()
    }
    assert naming.verify_manifest() == []


def test_verify_reports_a_tampered_manifest(tmp_path):
    path = naming.write_manifest(tmp_path / "m.toml")
    text = path.read_text().replace("sha256:", "sha256:00")
    path.write_text(text)
    problems = naming.verify_manifest(path)
    assert len(problems) == 1 and "outputs differs" in problems[0]
    assert "missing" in naming.verify_manifest(tmp_path / "none.toml")[0]


def test_split_is_seeded_stratified_and_disjoint():
    cal, ev = naming.split()
    cal2, _ = naming.split()
    assert cal["name"].tolist() == cal2["name"].tolist()
    assert not set(cal["name"]) & set(ev["name"])
    assert len(cal) + len(ev) == len(naming.xkcd_labelled())
    for term in colours.COLOURS:
        assert (cal["colour"] == term).sum() >= (ev["colour"] == term).sum() >= 1
    other, _ = naming.split(seed=1)
    assert other["name"].tolist() != cal["name"].tolist()
    with pytest.raises(ValueError, match="fraction"):
        naming.split(fraction=1.0)


def test_achromatic_names():
    ach = naming.xkcd_achromatic()
    assert {"white", "black", "grey"} <= set(ach["name"])
    assert all(naming.head_term(n) is None for n in ach["name"])


def test_munsell_chips_against_known_values():
    chips = naming.munsell_chips("real")
    assert len(chips) == 2734
    ok = chips[chips["in_gamut"]]
    assert 1000 < len(ok) < 2734
    # a mid-grey-ish neutral value axis is not in 'real'; check hue order instead: 5R is red,
    # 5Y yellow, 5G green, 5B blue, 5P purple in HSV hue (degrees)
    med = ok.groupby("hue")["H"].median()
    assert med["5R"] > 330 or med["5R"] < 15
    assert 40 < med["5Y"] < 65 and 120 < med["5G"] < 180 and 185 < med["5B"] < 215
    assert 260 < med["5P"] < 320
    # Munsell value tracks CIE L* (value ≈ L*/10 within a unit)
    assert np.all(np.abs(ok["value"] - ok["L"] / 10) < 1.0)
    with pytest.raises(ValueError, match="subset"):
        naming.munsell_chips("none")
