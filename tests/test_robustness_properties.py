"""Property-based robustness: bad input gives a typed error or a valid result, nothing else.

For each public function that checks its input, hypothesis draws arguments of the wrong
type, shape, range, NaN, infinity or emptiness (mixed with valid ones). Every call must
either return a valid result — no NaN where none is documented, masses that sum to 1 — or
raise ``ValueError`` / ``TypeError`` (the package's own errors subclass them: ManifestError,
CombinationSizeError, TotalConflictError). IndexError, ``cv2.error``, MemoryError,
AttributeError or KeyError fail the test, and so does a call that runs longer than
:data:`LIMIT_S` (a hang).
"""

from __future__ import annotations

import contextlib
import math
import signal
import threading

import numpy as np
import pytest
import tomli_w
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from nao_fusion.core import belief, colours, fuzzy, masses, rulebases, threshold
from nao_fusion.data import registry
from nao_fusion.vision import balls as vb

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
TYPED = (ValueError, TypeError)
LIMIT_S = 20.0  # far above any valid call here (the largest take well under a second)


class Hang(AssertionError):
    """A call ran past LIMIT_S."""


@contextlib.contextmanager
def _time_limit(seconds: float = LIMIT_S):
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise Hang(f"the call ran longer than {seconds} s")

    previous = signal.signal(signal.SIGALRM, handler)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def outcome(func, *args, **kwargs):
    """``func(*args, **kwargs)``, or None when it raised a typed error (anything else fails)."""
    with _time_limit():
        try:
            return func(*args, **kwargs)
        except TYPED:
            return None


# ------------------------------------------------------------------------------ strategies

junk = st.one_of(
    st.none(),
    st.booleans(),
    st.from_regex(r"-?[0-9]\.[0-9]{1,3}", fullmatch=True),  # "0.5" is a string, not a number
    st.integers(-(10**20), 10**20),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=5),
    st.binary(max_size=3),
    st.lists(st.floats(allow_nan=True), max_size=3),
    st.dictionaries(st.text(max_size=2), st.integers(), max_size=2),
)
numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-(10**6), 10**6), st.booleans()
)


def arrays(dtypes=(np.uint8, np.float64, np.int16, np.bool_), max_dims=4, max_side=6):
    return st.sampled_from(dtypes).flatmap(
        lambda dt: hnp.arrays(
            dt, hnp.array_shapes(min_dims=0, max_dims=max_dims, min_side=0, max_side=max_side)
        )
    )


images = st.one_of(
    hnp.arrays(np.uint8, st.tuples(st.integers(0, 40), st.integers(0, 40), st.just(3))),
    arrays(),
)
hough = st.dictionaries(
    st.sampled_from([*vb.HOUGH_DEFAULTS, "radius"]),
    st.one_of(numbers, st.sampled_from(list(vb.CHANNELS)), junk),
    max_size=4,
)
frame = masses.colour_frame()


@st.composite
def mass_functions(draw, max_focal: int = 3, batch: int = 2):
    """Valid mass functions on the colour frame (the hostile part is in the other arguments)."""
    k = draw(st.integers(1, max_focal))
    focal = draw(hnp.arrays(np.uint32, (batch, k), elements=st.integers(0, frame.omega)))
    raw = draw(hnp.arrays(np.float64, (batch, k), elements=st.floats(0.01, 1.0, allow_nan=False)))
    return belief.MassFunction(frame, focal, raw / raw.sum(axis=1, keepdims=True))


# ------------------------------------------------------------------------------ vision


@SETTINGS
@given(images, hough, st.sampled_from(["rgb", "bgr", "xyz", 3]))
def test_find_balls(image, params, order):
    out = outcome(vb.find_balls, image, order=order, **params)
    if out is not None:
        assert out.centres.shape == (len(out), 2) and out.radii.shape == (len(out),)
        assert np.isfinite(out.centres).all() and np.isfinite(out.radii).all()


@SETTINGS
@given(
    images,
    st.one_of(st.tuples(numbers, numbers, numbers), junk),
    st.sampled_from(["hsv", "lab", "rgb"]),
    st.one_of(st.just({}), st.fixed_dictionaries({"inner": numbers})),
)
def test_mean_colour(image, ball, space, selection):
    out = outcome(vb.mean_colour, image, ball, space, **selection)
    if out is not None:
        assert out.shape == (3,) and np.isfinite(out).all()


# ------------------------------------------------------------------------------ core


@SETTINGS
@example(42.0, 0.3)  # used to be wrapped into a certain orange
@example(4.2, True)  # ε = True used to be accepted
@given(st.one_of(arrays(max_dims=2), numbers, junk), st.one_of(numbers, junk))
def test_threshold_decide(y, eps):
    out = outcome(threshold.decide, y, eps)
    if out is not None:  # only outputs on the colour scale are decided (42 is not wrapped)
        arr = np.asarray(y, dtype=float)
        assert (np.isnan(arr) | ((arr >= 0.5) & (arr <= 9.5))).all()
        lower, upper, certain = out
        assert lower.dtype.kind == "i" and certain.dtype == bool
        assert ((lower >= -1) & (lower < 9) & (upper >= -1) & (upper < 9)).all()


@SETTINGS
@example(42.0, 0.3)
@example(4.2, False)
@given(st.one_of(arrays(max_dims=2), numbers, junk), st.one_of(numbers, junk))
def test_masses_from_fuzzy_output(y, eps):
    out = outcome(masses.from_fuzzy_output, y, eps)
    if out is not None:
        arr = np.asarray(y, dtype=float)
        assert (np.isnan(arr) | ((arr >= 0.5) & (arr <= 9.5))).all()
        assert not isinstance(eps, bool)
        assert np.isfinite(out.mass).all()
        np.testing.assert_allclose(out.mass.sum(axis=-1), 1.0, atol=1e-9)


@SETTINGS
@given(st.one_of(arrays(dtypes=(np.int64, np.float64, np.bool_)), junk))
def test_masses_from_votes(votes):
    out = outcome(masses.from_votes, votes, frame)
    if out is not None:
        np.testing.assert_allclose(out.mass.sum(axis=-1), 1.0, atol=1e-9)


@SETTINGS
@given(
    st.one_of(
        st.lists(st.one_of(st.text(max_size=3), junk), max_size=25),
        st.text(max_size=4),
        junk,
    )
)
def test_frame(labels):
    out = outcome(belief.Frame, labels)
    if out is not None:
        assert 1 <= out.n <= belief.MAX_LABELS


@SETTINGS
@given(
    st.dictionaries(
        st.one_of(
            st.sampled_from(frame.labels),
            st.tuples(st.sampled_from(frame.labels), st.text(max_size=3)),
            st.integers(-3, 600),
            st.none(),
            st.floats(),
            st.text(max_size=3),
        ),
        numbers,
        max_size=4,
    )
)
def test_frame_mass(spec):
    out = outcome(frame.mass, spec)
    if out is not None:
        assert np.isfinite(out.mass).all() and math.isclose(out.mass.sum(), 1.0, abs_tol=1e-9)


def _discounted(n: int) -> list[belief.MassFunction]:
    rng = np.random.default_rng(n)
    return [belief.discount(masses.from_fuzzy_output(rng.uniform(1, 9, 2), 0.3), 0.8)] * n


@SETTINGS
@example(_discounted(16), "pcr6", {})  # used to die with MemoryError
@example(_discounted(18), "dubois_prade", {})  # used to hang
@given(
    st.lists(mass_functions(), min_size=1, max_size=24),
    st.sampled_from([*belief.RULES, "murphy"]),
    st.dictionaries(
        st.sampled_from(["method", "on_total_conflict", "weights", "florea_x", "bogus"]),
        st.one_of(st.sampled_from(["dense", "sparse", "vacuous", "raise"]), numbers, junk),
        max_size=2,
    ),
)
def test_combine(sources, rule, options):
    out = outcome(belief.combine, sources, rule=rule, **options)
    if out is not None:
        assert np.isfinite(out.mass).all() and (out.mass >= -1e-12).all()
        np.testing.assert_allclose(out.mass.sum(axis=-1), 1.0, atol=1e-6)


@SETTINGS
@example(masses.from_fuzzy_output(4.2, 0.3), "0.5")  # used to be read as 0.5
@given(mass_functions(), st.one_of(arrays(max_dims=2), numbers, junk))
def test_discount(m, reliability):
    out = outcome(belief.discount, m, reliability)
    if out is not None:
        assert np.isfinite(out.mass).all()
        np.testing.assert_allclose(out.mass.sum(axis=-1), 1.0, atol=1e-9)


@SETTINGS
@given(
    mass_functions(),
    st.one_of(st.sampled_from(["pignistic", "belief", "plausibility"]), junk),
    st.one_of(numbers, st.none(), junk),
    st.one_of(st.sampled_from(["first", "reject"]), junk),
)
def test_decide(m, criterion, reject, ties):
    out = outcome(belief.decide, m, criterion, reject, ties=ties)
    if out is not None:
        assert ((out >= -1) & (out < frame.n)).all()


@SETTINGS
@given(
    st.one_of(arrays(max_dims=2), numbers, junk),
    st.lists(numbers, min_size=0, max_size=5),
)
def test_membership_functions(x, params):
    kind = ("triangle", "trapezoid", "circular_trapezoid")[len(params) % 3]
    mf = outcome(fuzzy.MembershipFunction, kind, tuple(params))
    if mf is not None:
        out = outcome(mf, x)
        if out is not None:
            assert ((out >= 0) & (out <= 1)).all()  # NaN x gives NaN μ: documented as is


RULE_BASE = {
    "system": {"name": "tiny", "space": "hsv"},
    "variables": [
        {
            "name": "H",
            "range": [0, 360],
            "circular": True,
            "period": 360,
            "terms": {"red": ["circular_trapezoid", 330, 345, 5, 15]},
        },
        {"name": "S", "range": [0, 1], "terms": {"high": ["trapezoid", 0.4, 0.6, 1, 1]}},
    ],
    "rules": {"lines": ["H is red and S is high -> red"]},
}
toml_values = st.one_of(
    st.booleans(),
    st.integers(-(10**6), 10**6),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=6),
    st.lists(st.one_of(st.integers(-5, 400), st.text(max_size=3)), max_size=5),
)


@SETTINGS
@given(
    st.sampled_from(
        [
            ("system", "period"),
            ("system", "space"),
            ("variables", 0, "range"),
            ("variables", 0, "circular"),
            ("variables", 0, "period"),
            ("variables", 0, "name"),
            ("variables", 1, "terms", "high"),
            ("variables", 0, "terms", "red"),
            ("rules", "lines"),
        ]
    ),
    toml_values,
)
def test_rule_base_toml(path, value):
    import copy

    doc = copy.deepcopy(RULE_BASE)
    target = doc
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    out = outcome(rulebases.loads, tomli_w.dumps(doc), source="random.toml")
    if out is not None:
        y = out.evaluate(np.array([[350.0, 0.9]]))
        assert y.shape == (1,)


# ------------------------------------------------------------------------------ data


@SETTINGS
@given(
    st.sampled_from(
        [
            ("seed",),
            ("name",),
            ("generator",),
            ("parameters",),
            ("parameters", "colours"),
            ("parameters", "balls_per_scene"),
            ("parameters", "lightings"),
            ("parameters", "distances_m"),
            ("parameters", "replicates"),
            ("parameters", "hough"),
            ("split", "calibration_replicates"),
            ("outputs",),
        ]
    ),
    toml_values,
)
def test_read_manifest(tmp_path_factory, path, value):
    folder = tmp_path_factory.mktemp("manifests")
    manifest = {
        "name": "m",
        "generator": "balls",
        "seed": 1,
        "parameters": {
            "colours": ["red", "blue"],
            "balls_per_scene": 1,
            "lightings": ["daylight"],
            "distances_m": [1.4],
            "replicates": 1,
        },
        "split": {"calibration_replicates": 0},
    }
    target = manifest
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    (folder / "m.toml").write_text(tomli_w.dumps(manifest))
    with _time_limit():
        try:
            out = registry.read_manifest("m", manifest_dir=folder)
        except registry.ManifestError as exc:
            assert "m.toml" in str(exc)  # every problem names the file
            return
    assert registry._kind(out).count(out) >= 1


@SETTINGS
@given(images, st.one_of(st.integers(-2, 12), junk))
def test_encode_png(image, compression):
    out = outcome(registry.encode_png, image, compression)
    if out is not None:
        assert out[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("space", ["hsv", "lab"])
@SETTINGS
@given(st.one_of(arrays(max_dims=3), numbers, junk))
def test_colour_conversions(space, rgb):
    func = colours.to_hsv if space == "hsv" else colours.to_lab
    out = outcome(func, rgb)
    if out is not None:
        assert np.isfinite(out).all()


@SETTINGS
@given(st.one_of(numbers, junk, st.integers(-3, 64)))
def test_check_jobs(jobs):
    out = outcome(registry.check_jobs, jobs)
    if out is not None:
        assert isinstance(out, int) and out >= 1


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.one_of(hnp.arrays(np.float64, (12, 3), elements=st.floats(-1, 1)), arrays()),
    st.one_of(
        st.just(np.tile([0.0, 0.0, 1.0], (12, 1))),
        hnp.arrays(np.float64, (12, 3), elements=st.floats(allow_nan=True)),
        arrays(),
    ),
    st.one_of(st.lists(st.integers(-2, 14), max_size=3), arrays(max_dims=2), junk),
    st.one_of(st.floats(0.01, 2.0), numbers, junk),
)
@example(  # one valid call at least: a flat patch, upward normals
    np.column_stack([np.random.default_rng(0).random((12, 2)) * 0.1, np.zeros(12)]),
    np.tile([0.0, 0.0, 1.0], (12, 1)),
    [0, 5],
    0.2,
)
def test_shot352(points, normals, keypoints, radius):
    from nao_fusion.vision.shot import SHOT_LENGTH, shot352

    out = outcome(shot352, points, normals, keypoints, radius)
    if out is not None:
        desc, lrfs = out
        assert desc.shape[1:] == (SHOT_LENGTH,) and lrfs.shape[1:] == (3, 3)
        # NaN rows are documented (no frame, too few neighbours); a row is all or nothing
        assert (np.isnan(desc).all(axis=1) | np.isfinite(desc).all(axis=1)).all()
