"""The exact colour map (nao_fusion.core.colour_table): the 24-bit table, its key and its cache.

The full tables of the shipped HSV and Lab rule bases are built once per machine in the
user's cache directory (a few seconds each) and loaded by the ``tables`` fixture; the tests
that corrupt a cache do it in a temporary cache directory.
"""

from __future__ import annotations

import shutil

import _fuzzy_reference as reference
import numpy as np
import pytest

from nao_fusion.core import colour_table as ct
from nao_fusion.core import colours, rulebases
from nao_fusion.core.fuzzy import ColourLUT, colour_map


@pytest.fixture(scope="session")
def tables():
    """Shipped rule base -> its ColourTable (built or loaded from the user's cache)."""
    return {name: ct.colour_table(rulebases.load(name)) for name in ("hsv", "lab")}


def _smooth_photo() -> np.ndarray:
    """scikit-image's coffee photo (bundled), 400 × 600 RGB uint8: smooth regions and edges."""
    from skimage import data

    return data.coffee()


def _random_image(seed: int) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 256, (240, 320, 3), dtype=np.uint8)


@pytest.mark.parametrize("name", ["hsv", "lab"])
@pytest.mark.parametrize("image", ["photo", "random"])
def test_colour_map_is_direct_evaluation_bit_for_bit(tables, name, image):
    fis = tables[name].system
    img = _smooth_photo() if image == "photo" else _random_image(1)
    got = colour_map(img, fis)
    direct = fis.evaluate(fis.inputs_from_rgb(img))
    assert got.shape == img.shape[:2] and got.dtype == np.float64
    np.testing.assert_array_equal(got, direct)  # NaN in the same places, equal elsewhere
    # and within 1e-9 of the definition evaluated rule by rule
    flat = fis.inputs_from_rgb(img.reshape(-1, 3)[::7])
    want = reference.evaluate(fis, flat)
    np.testing.assert_array_equal(np.isnan(got.reshape(-1)[::7]), np.isnan(want))
    assert np.nanmax(np.abs(got.reshape(-1)[::7] - want)) <= 1e-9


@pytest.mark.parametrize("name", ["hsv", "lab"])
def test_table_subsample_equals_direct_evaluation(tables, name):
    table = tables[name]
    idx = np.random.default_rng(7).integers(0, ct.N_COLOURS, 100_000)
    idx[:256] = np.arange(256) * 0x010101  # the greys
    rgb = np.stack([idx >> 16, (idx >> 8) & 255, idx & 255], axis=-1).astype(np.uint8)
    x = table.system.inputs_from_rgb(rgb)
    np.testing.assert_array_equal(table.table[idx], table.system.evaluate(x))
    want = reference.evaluate(table.system, x)
    np.testing.assert_array_equal(np.isnan(table.table[idx]), np.isnan(want))
    assert np.nanmax(np.abs(table.table[idx] - want)) <= 1e-9
    assert not table.table.flags.writeable


def test_bgr_order_and_any_leading_shape(tables):
    fis = tables["hsv"].system
    img = _random_image(2)[:20, :30]
    np.testing.assert_array_equal(
        colour_map(img[..., ::-1], fis, order="bgr"), colour_map(img, fis)
    )
    flat = img.reshape(-1, 3)
    np.testing.assert_array_equal(colour_map(flat, fis), colour_map(img, fis).ravel())
    assert colour_map(flat[0], fis).shape == ()


@pytest.mark.parametrize(
    ("image", "match"),
    [
        (np.zeros((4, 4, 3)), "uint8"),
        (np.zeros((4, 4, 3), dtype=np.uint16), "uint8"),
        (np.zeros((4, 4, 4), dtype=np.uint8), r"shape \(\.\.\., 3\)"),
        (np.zeros((4, 4), dtype=np.uint8), r"shape \(\.\.\., 3\)"),
    ],
)
def test_bad_images_are_refused_by_name(tables, image, match):
    for system in (tables["hsv"].system, ColourLUT(tables["hsv"].system, bits=4)):
        with pytest.raises(ValueError, match=f"image: .*{match}"):
            colour_map(image, system)


def test_bad_system_and_order():
    with pytest.raises(TypeError, match="SugenoSystem"):
        colour_map(np.zeros((2, 2, 3), np.uint8), "hsv")
    with pytest.raises(TypeError, match="SugenoSystem"):
        ct.content_key("hsv")
    with pytest.raises(ValueError, match="order"):
        ct.ColourTable(None, np.zeros(1), "", "built")(np.zeros((1, 3), np.uint8), order="grb")


def test_chunked_builder_on_a_sub_cube(tables):
    fis = tables["lab"].system
    levels = np.array([0, 1, 17, 64, 127, 128, 200, 254, 255])
    sub = ct.build_table(fis, levels, chunk_red=2)  # 5 chunks, the last one short
    r, g, b = (a.ravel() for a in np.meshgrid(levels, levels, levels, indexing="ij"))
    rgb = np.stack([r, g, b], axis=-1).astype(np.uint8)
    np.testing.assert_array_equal(sub, fis.evaluate(fis.inputs_from_rgb(rgb)))
    np.testing.assert_array_equal(sub, tables["lab"].table[ct.rgb_index(rgb)])
    with pytest.raises(ValueError, match="levels"):
        ct.build_table(fis, [0, 256])


def test_conversions_are_elementwise():
    """An input's HSV or Lab does not depend on the rest of the array (the table relies on it)."""
    rgb = np.random.default_rng(5).integers(0, 256, (50_000, 3), dtype=np.uint8)
    perm = np.random.default_rng(6).permutation(len(rgb))
    for convert in (colours.to_hsv, colours.to_lab):
        whole = convert(rgb)
        np.testing.assert_array_equal(convert(rgb[perm]), whole[perm])
        np.testing.assert_array_equal(np.array([convert(p) for p in rgb[:200]]), whole[:200])
        np.testing.assert_array_equal(convert(rgb.reshape(250, 200, 3)).reshape(-1, 3), whole)


# ------------------------------------------------------------------ the key
def _variant(text: str, old: str, new: str):
    assert old in text
    return rulebases.loads(text.replace(old, new, 1), source="variant.toml")


def test_key_follows_the_content_of_the_rule_base():
    from importlib import resources

    text = resources.files(rulebases).joinpath("hsv.toml").read_text(encoding="utf-8")
    base = ct.content_key(rulebases.loads(text, source="hsv.toml"))
    assert base == ct.content_key(rulebases.load("hsv")) and len(base) == 64
    # name, description and source do not change y: same key
    assert ct.content_key(_variant(text, 'name = "hsv"', 'name = "other"')) == base
    changed = [
        _variant(text, "330, 345, 5, 15", "330, 345, 5, 16"),  # a breakpoint
        _variant(text, "-> brown (weight 0.54)", "-> brown (weight 0.55)"),  # a weight
        _variant(
            text,
            "S is mid and V is low -> brown (weight 0.54)",
            "S is mid and V is low -> red (weight 0.54)",
        ),
        _variant(text, "-inf, -inf, 0.08, 0.15", "-1e9, -1e9, 0.08, 0.15"),
    ]
    keys = {ct.content_key(s) for s in changed}
    assert base not in keys and len(keys) == len(changed)
    fis = rulebases.load("hsv")
    swapped = fis.with_rules([fis.rules[1], fis.rules[0], *fis.rules[2:]])  # order breaks ties
    assert ct.content_key(swapped) != base
    assert ct.content_key(rulebases.load("lab")) != base


# ------------------------------------------------------------------ the cache
@pytest.fixture
def cache_with_hsv(tables, tmp_path, monkeypatch):
    """A private cache directory holding a copy of the HSV table and its checksum."""
    fis = tables["hsv"].system
    src = ct.cache_path(fis)  # where the session's table was cached
    monkeypatch.setenv("NAO_FUSION_CACHE", str(tmp_path))
    path = ct.cache_path(fis)
    assert path.parent.parent == tmp_path
    shutil.copyfile(src, path)
    shutil.copyfile(src.with_suffix(".sha256"), path.with_suffix(".sha256"))
    real = tables["hsv"].table
    ct.forget()
    yield fis, path, real
    ct.forget()


def test_cache_is_per_user_and_private(tables, monkeypatch, tmp_path):
    import tempfile

    monkeypatch.delenv("NAO_FUSION_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    path = ct.cache_path(tables["hsv"].system)
    assert path.parent == tmp_path / "xdg" / "nao-fusion" / "colour-tables"
    monkeypatch.delenv("XDG_CACHE_HOME")
    default = ct.cache_path(tables["hsv"].system)
    assert not default.is_relative_to(tempfile.gettempdir())
    monkeypatch.setenv("NAO_FUSION_CACHE", str(tmp_path / "here"))
    path = ct.cache_path(tables["hsv"].system)
    assert path.parent == tmp_path / "here" / "colour-tables"
    assert path.parent.stat().st_mode & 0o077 == 0  # created private to the user
    path.parent.chmod(0o777)  # others could plant a table: refused
    with pytest.raises(PermissionError, match="writable by other users"):
        ct.cache_path(tables["hsv"].system)
    path.parent.chmod(0o700)


def test_a_good_cache_is_loaded(cache_with_hsv):
    fis, path, real = cache_with_hsv
    loaded = ct._load(path, fis)
    np.testing.assert_array_equal(loaded, real)
    assert ct.colour_table(fis).source == "cache"


@pytest.mark.parametrize(
    "damage",
    ["truncate", "flip_byte", "checksum", "tamper_consistently", "missing_checksum", "header"],
)
def test_a_damaged_cache_is_detected(cache_with_hsv, damage):
    fis, path, _ = cache_with_hsv
    digest = path.with_suffix(".sha256")
    data = bytearray(path.read_bytes())
    if damage == "truncate":
        path.write_bytes(bytes(data[: len(data) // 2]))
    elif damage == "flip_byte":
        data[len(data) // 3] ^= 0x40
        path.write_bytes(bytes(data))
    elif damage == "checksum":
        digest.write_text("0" * 64 + "\n")
    elif damage == "tamper_consistently":  # new values *and* a matching checksum
        import hashlib

        arr = np.frombuffer(bytes(data), np.uint8).copy()
        body = arr[128:].view("<f8")
        body[:] = np.where(np.isnan(body), 5.0, np.nan)
        path.write_bytes(arr.tobytes())
        digest.write_text(hashlib.sha256(arr.tobytes()).hexdigest() + "\n")
    elif damage == "missing_checksum":
        digest.unlink()
    elif damage == "header":
        import hashlib

        bad = bytes(data).replace(b"'<f8'", b"'<f4'", 1)
        path.write_bytes(bad)
        digest.write_text(hashlib.sha256(bad).hexdigest() + "\n")
    assert ct._load(path, fis) is None


def test_a_damaged_cache_is_rebuilt(cache_with_hsv):
    fis, path, real = cache_with_hsv
    path.write_bytes(path.read_bytes()[:1000])  # truncated
    table = ct.colour_table(fis)
    assert table.source == "built"
    np.testing.assert_array_equal(table.table, real)
    ct.forget()
    assert ct.colour_table(fis).source == "cache"  # the rebuilt file checks out
    assert not list(path.parent.glob("*.tmp"))
