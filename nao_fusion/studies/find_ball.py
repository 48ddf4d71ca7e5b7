"""Appendix B: "NAO, please find the purple ball!" — search, detect, fuse, decide, answer.

Thesis Appendix B (Fig. B.1 "Ball searching flow"; titles only: B.1 speech recognition,
B.2 motion to find the ball, B.3 two cameras detect balls, B.4 fusion and decision) and
§2.1.2 (the scenario). Everything but the order of the steps is *not available* in the
thesis; our choices are in docs/design.md §4.33–4.36. One **episode**:

1. a seeded room (:func:`episode_setup`): 3–6 balls of distinct colours on the floor around
   the robot, neutral distractor boxes, one of the named lights; the colour requested
   (absent from the room in about one episode in ten, to see whether the robot says so);
2. the robot stands at the origin and turns its head (:class:`nao_fusion.sim.robot.NaoHead`)
   through the search pattern while the IP camera, fixed on a shelf, watches the room;
3. every view of every camera: Hough balls → mean HSV colour → Sugeno y → mass
   (ε = 0.25, thesis §3.3); each detection's floor position from the camera geometry (the
   ray through its centre meets the plane z = ball radius), rejected when the apparent radius
   does not fit that distance;
4. detections are associated by floor position into **tracks** (one per ball); a track's
   fused mass combines all its detections, each discounted by its camera's reliability and
   by the age of its view (×λ per view); the search stops when one track's fused BetP of the
   requested colour reaches τ, or when the pattern ends ("I could not find it");
5. the answer: the head turns to centre the ball, the position is measured again in that
   view, and the robot says where the ball is.

The expensive part (rendering, detection) is shared by every *method* — camera set (NAO
alone, NAO + IP) × combination rule — so :func:`run_episode` renders views one at a time and
feeds each to every method still searching, until all have stopped.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pandas as pd

from nao_fusion.core import belief, colours, masses, rulebases
from nao_fusion.core.scalars import is_whole_number
from nao_fusion.evaluation import statistics
from nao_fusion.evaluation.tables import interval_text
from nao_fusion.sim import cameras, lighting, scenes
from nao_fusion.sim.robot import NaoHead, SearchPattern, default_search_pattern
from nao_fusion.speech import recognition
from nao_fusion.studies.colour_fusion import combine_sources
from nao_fusion.vision import balls as vision_balls

__all__ = [
    "ASK_AGAIN",
    "CAMERA_SETS",
    "CAUTIOUS_RULES",
    "DISCOUNT_RELIABILITY",
    "GIVE_UP",
    "IP_WATCHER",
    "RULES",
    "Detection",
    "EpisodeResult",
    "EpisodeSetup",
    "Method",
    "View",
    "answer_text",
    "at_tau",
    "centre_on",
    "decide",
    "decide_rules",
    "decide_taus",
    "episode_record",
    "episode_setup",
    "episodes_table",
    "fusion_gain",
    "listen",
    "methods",
    "observe",
    "quick_search_pattern",
    "rule_comparison",
    "run_episode",
    "run_episodes",
    "summary_cells",
    "summary_table",
]

#: ε of the masses (thesis §3.3; the value of the chapter-3 tables, docs/design.md §4.4).
EPSILON = 0.25

#: Discount reliability r of each camera (docs/design.md §4.7): its reliable detection rate
#: at ε = 0.25, HSV, on the calibration split of the ``balls`` dataset, as
#: ``studies.colour_observations.discount_reliability`` gives (notebook 05 prints it;
#: tests/test_find_ball.py checks it against the dataset when that is built).
DISCOUNT_RELIABILITY: dict[str, float] = {"nao": 0.4481, "ip": 0.5259}

#: The fused BetP of the requested colour at which the robot stops (our choice; the episode
#: table also holds the sweep :data:`TAUS`).
TAU = 0.7

#: The thresholds τ of the sweep around :data:`TAU` (the table ``08_tau_sweep``).
TAUS: tuple[float, ...] = (0.6, 0.7, 0.8, 0.9)

#: Each view older than the current one multiplies a detection's reliability by λ (our
#: choice: a view from five steps ago counts about a third as much).
FORGETTING = 0.8

#: Two detections whose floor positions are closer than this (m) are the same ball.
GATE_M = 0.3

#: Radius of the balls (m), known to the robot.
BALL_RADIUS_M = 0.05

#: The rules compared (thesis §3.3.2; docs/design.md §4.8), and Denœux's cautious rule for
#: sources that need not be distinct (docs/design.md §4.28, §4.41): successive views of one
#: ball by one camera are anything but distinct sources.
RULES: tuple[str, ...] = ("dempster", "yager", "florea", "cautious")

#: The rules for non-distinct sources (they need masses with m(Ω) > 0). ``normalized_cautious``
#: has the same BetP as ``cautious`` (BetP divides by 1 − m(∅)), hence the same decisions, and
#: is not a separate method here.
CAUTIOUS_RULES: tuple[str, ...] = ("cautious", "normalized_cautious")

#: Camera sets compared: NAO alone against NAO + IP.
CAMERA_SETS: dict[str, tuple[str, ...]] = {"nao": ("nao",), "nao+ip": ("nao", "ip")}

#: The IP camera watching the room: on a shelf 1.3 m high, 0.9 m to the robot's left and
#: 0.4 m behind it, aimed at the floor 1.5 m ahead (our choice; thesis Fig. 3.12 shows an IP
#: camera beside the robot).
IP_WATCHER = cameras.IP_CAMERA.at((-0.4, 0.9, 1.3), (1.5, 0.0, 0.0))

#: NAO streams QVGA (320 × 240, ALVideoDevice's kQVGA) while it searches: a quarter of the
#: pixels of VGA, so the scan renders four times faster. Our choice.
NAO_SEARCH_RESOLUTION = (320, 240)

#: The IP camera streams 480 × 360 (our choice, for the same reason).
IP_SEARCH_RESOLUTION = (480, 360)


def hough_for(width: int) -> dict:
    """:data:`nao_fusion.vision.balls.HOUGH_DEFAULTS` (tuned at 640 px wide) with every
    length scaled to an image ``width`` pixels wide (our choice)."""
    d = vision_balls.HOUGH_DEFAULTS
    s = width / 640.0
    return {
        **d,
        "blur": d["blur"] * s,
        "min_dist": d["min_dist"] * s,
        "min_radius": max(2, round(d["min_radius"] * s)),
        "max_radius": round(d["max_radius"] * s),
    }


_FRAME = masses.colour_frame()


@dataclass(frozen=True)
class Method:
    """One way of deciding: the cameras used and the combination rule."""

    cameras: tuple[str, ...]
    rule: str

    @property
    def label(self) -> str:
        return f"{'+'.join(self.cameras)}/{self.rule}"


def methods() -> tuple[Method, ...]:
    """Every camera set × rule, NAO alone first."""
    return tuple(Method(cams, rule) for cams in CAMERA_SETS.values() for rule in RULES)


# --------------------------------------------------------------------------------------------
# The room
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class EpisodeSetup:
    """What an episode starts from: the seed, the room and the colour asked for."""

    seed: int
    scene: scenes.Scene
    requested: str

    @property
    def present(self) -> bool:
        return any(b.colour == self.requested for b in self.scene.balls)

    def target(self) -> scenes.Ball | None:
        """The ball of the requested colour, or None when the room has none."""
        return next((b for b in self.scene.balls if b.colour == self.requested), None)


def _seeds(seed: int, *key: int) -> np.random.SeedSequence:
    return np.random.SeedSequence(int(seed), spawn_key=tuple(key))


def episode_setup(seed: int, requested: str | None = None) -> EpisodeSetup:
    """The seeded room of episode ``seed`` (docs/design.md §4.35).

    3–6 balls of distinct colours at 0.8–2.6 m from the robot, bearings within ±75°, at
    least 0.35 m apart; 3 distractor boxes at 1–3.4 m (they may hide a ball from one camera);
    one of the named lights (:data:`nao_fusion.sim.lighting.LIGHTINGS`); a random floor. The
    colour requested is ``requested`` if given, else one of the balls' colours, or (with
    probability 0.1) a colour that is not in the room.

    Raises
    ------
    ValueError
        ``requested`` is not one of the nine colour terms.
    """
    if not is_whole_number(seed) or seed < 0:
        raise ValueError(f"seed: expected a non-negative integer, got {seed!r}")
    if requested is not None:
        colours.colour_index(requested)
    rng = np.random.default_rng(_seeds(seed, 0))
    n = int(rng.integers(3, 7))
    chosen = tuple(str(c) for c in rng.choice(colours.COLOURS, n, replace=False))
    placed: list[np.ndarray] = []
    while len(placed) < n:
        bearing = np.radians(rng.uniform(-75.0, 75.0))
        distance = rng.uniform(0.8, 2.6)
        xy = distance * np.array([np.cos(bearing), np.sin(bearing)])
        if all(np.linalg.norm(xy - q) >= 0.35 for q in placed):
            placed.append(xy)
    ball_list = tuple(
        scenes.Ball(c, (float(q[0]), float(q[1])), BALL_RADIUS_M)
        for c, q in zip(chosen, placed, strict=True)
    )
    boxes = []
    while len(boxes) < 3:
        bearing = np.radians(rng.uniform(-80.0, 80.0))
        distance = rng.uniform(1.0, 3.4)
        xy = distance * np.array([np.cos(bearing), np.sin(bearing)])
        size = tuple(float(s) for s in rng.uniform([0.2, 0.2, 0.15], [0.45, 0.45, 0.5]))
        if all(np.linalg.norm(xy - q) >= 0.25 + max(size[:2]) for q in placed):
            albedo = scenes.DISTRACTOR_ALBEDOS[int(rng.integers(len(scenes.DISTRACTOR_ALBEDOS)))]
            boxes.append(
                scenes.Box((float(xy[0]), float(xy[1])), size, rng.uniform(0, np.pi), albedo)
            )
    names = sorted(lighting.LIGHTINGS)
    light = lighting.LIGHTINGS[names[int(rng.integers(len(names)))]]
    room = scenes.Room(
        x_range=(-1.5, 4.5),
        y_range=(-4.0, 4.0),
        floor=("parquet", "tiles", "carpet")[int(rng.integers(3))],
        texture_seed=int(rng.integers(8)),
    )
    if requested is None:
        absent = [c for c in colours.COLOURS if c not in chosen]
        if rng.random() < 0.1:
            requested = str(absent[int(rng.integers(len(absent)))])
        else:
            requested = chosen[int(rng.integers(n))]
    scene = scenes.Scene(ball_list, light, room, tuple(boxes), (), f"find_ball_{seed}")
    return EpisodeSetup(int(seed), scene, requested)


# --------------------------------------------------------------------------------------------
# Views and detections
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Detection:
    """One ball found in one camera's view.

    ``u, v, r`` pixels; ``x, y`` its floor position (m, world) from the camera geometry;
    ``y_sugeno`` the Sugeno output of its mean HSV colour (NaN when no rule fired).
    """

    camera: str
    view: int
    u: float
    v: float
    r: float
    x: float
    y: float
    y_sugeno: float


@dataclass
class View:
    """One step of the search: the head angles, the time, each camera's image and detections."""

    index: int
    yaw_deg: float
    pitch_deg: float
    time_s: float
    images: dict = field(default_factory=dict)
    detections: list = field(default_factory=list)


def floor_position(camera: cameras.Camera, u: float, v: float, height_m: float):
    """Where the ray through pixel (u, v) meets the plane z = ``height_m`` (world, m).

    Returns
    -------
    (x, y, range_m) or None
        None when the ray does not go down to the plane (the pixel is above the horizon).
    """
    k = camera.intrinsics
    ray_cam = np.array([(u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0])
    ray = camera.pose.rotation().T @ ray_cam
    origin = np.asarray(camera.pose.position)
    if ray[2] >= -1e-6:
        return None
    t = (height_m - origin[2]) / ray[2]
    point = origin + t * ray
    return float(point[0]), float(point[1]), float(np.linalg.norm(point - origin))


def _detect(
    image: np.ndarray, camera: cameras.Camera, view: int, system, hough: dict
) -> list[Detection]:
    found = vision_balls.find_balls(image, **hough)
    out = []
    k = camera.intrinsics
    f = 0.5 * (k.fx + k.fy)
    for ball in found:
        hit = floor_position(camera, ball.x, ball.y, BALL_RADIUS_M)
        if hit is None:
            continue
        x, y, rng_m = hit
        expected = f * BALL_RADIUS_M / max(rng_m, 1e-6)
        if not 0.6 <= ball.r / expected <= 1.6 or rng_m > 6.0:
            continue  # a circle whose size does not fit its distance is not a floor ball
        hsv = vision_balls.mean_colour(image, ball, "hsv")
        y_s = float(system.evaluate(hsv)) if np.all(np.isfinite(hsv)) else np.nan
        out.append(Detection(camera.name, view, ball.x, ball.y, ball.r, x, y, y_s))
    return out


def _resized(camera: cameras.Camera, size: tuple[int, int]) -> cameras.Camera:
    """The same camera streaming ``size`` = (width, height) pixels, same field of view."""
    k = camera.intrinsics
    return replace(camera, intrinsics=cameras.Intrinsics.from_fov(*size, k.hfov_deg, k.vfov_deg))


def _nao_search_camera(head: NaoHead, yaw: float, pitch: float) -> cameras.Camera:
    return _resized(head.camera(yaw, pitch), NAO_SEARCH_RESOLUTION)


# --------------------------------------------------------------------------------------------
# Tracks and fusion
# --------------------------------------------------------------------------------------------


class _Tracker:
    """Associates one camera set's detections by floor position; discounts each track's masses.

    The tracks and the discounted sources do not depend on the combination rule: one tracker
    serves every rule of a camera set (:func:`decide_rules`).
    """

    def __init__(
        self, cameras: tuple[str, ...], reliability: dict, forgetting: float, gate_m: float
    ):
        self.cameras = tuple(cameras)
        self.reliability = reliability
        self.forgetting = forgetting
        self.gate_m = gate_m
        self.tracks: list[list[Detection]] = []
        # per track: its detections' masses, focal sets and masses stacked (n_detections, 2)
        self.focal: list[list[np.ndarray]] = []
        self.mass: list[list[np.ndarray]] = []

    def add(self, detections: list[Detection]) -> None:
        used: set[tuple[str, int]] = set()  # a track takes one detection per camera and view
        mine = [d for d in detections if d.camera in self.cameras]
        if not mine:
            return
        # every detection's mass once, when it arrives (it does not depend on the view)
        m = masses.from_fuzzy_output(np.array([d.y_sugeno for d in mine]), EPSILON, _FRAME)
        for j, det in enumerate(mine):
            best, best_d = None, self.gate_m
            for i in range(len(self.tracks)):
                if (det.camera, i) in used:
                    continue
                d = float(np.hypot(*(self.position(i) - (det.x, det.y))))
                if d < best_d:
                    best, best_d = i, d
            if best is None:
                self.tracks.append([det])
                self.focal.append([m.focal[j]])
                self.mass.append([m.mass[j]])
                best = len(self.tracks) - 1
            else:
                self.tracks[best].append(det)
                self.focal[best].append(m.focal[j])
                self.mass[best].append(m.mass[j])
            used.add((det.camera, best))

    def position(self, i: int) -> np.ndarray:
        """Floor position of track ``i``: the mean of its detections (m)."""
        return np.mean([(d.x, d.y) for d in self.tracks[i]], axis=0)

    def sources(self, now: int) -> list[list[belief.MassFunction]]:
        """Per track, its detections' masses discounted by camera and age at view ``now``.

        One discounting of the track's stacked masses (the same element-wise arithmetic as
        discounting each alone), split into one source per detection.
        """
        out = []
        for i, track in enumerate(self.tracks):
            r = np.array(
                [self.reliability[d.camera] * self.forgetting ** (now - d.view) for d in track]
            )
            stacked = belief.MassFunction(
                _FRAME, np.stack(self.focal[i]), np.stack(self.mass[i]), validate=False
            )
            discounted = belief.discount(stacked, r)
            out.append([discounted[j] for j in range(len(track))])
        return out


def _fused_betp(sources: list[list[belief.MassFunction]], rule: str) -> np.ndarray:
    """BetP over the nine colours of every track's fused mass, shape (n_tracks, 9)."""
    out = np.zeros((len(sources), len(colours.COLOURS)))
    for i, track in enumerate(sources):
        fused = track[0] if len(track) == 1 else _combine(track, rule)
        out[i] = fused.pignistic()
    return out


def _combine(sources, rule: str):
    if rule in ("dempster", "yager", "florea"):
        options = {"method": "dense"}
        if rule == "dempster":
            options["on_total_conflict"] = "vacuous"
        return belief.combine(sources, rule=rule, **options)
    return combine_sources(sources, rule)


@dataclass
class MethodTrace:
    """How one method searched: its tracks' BetP after each view, and where it stopped."""

    method: Method
    betp: list = field(default_factory=list)  # per view: (n_tracks, 9)
    positions: list = field(default_factory=list)  # per view: (n_tracks, 2)
    stop_view: int | None = None
    chosen: int | None = None

    @property
    def found(self) -> bool:
        return self.chosen is not None


@dataclass
class EpisodeResult:
    """An episode: its setup, the views rendered, and every method's trace."""

    setup: EpisodeSetup
    pattern: SearchPattern
    views: list
    traces: dict  # method label → MethodTrace
    tau: float = TAU


def observe(
    setup: EpisodeSetup,
    pattern: SearchPattern | None = None,
    *,
    keep_images: bool = False,
    cameras_used: tuple[str, ...] = ("nao", "ip"),
) -> list[View]:
    """Render and detect every view of the search pattern in the room of ``setup``.

    NAO's view at each head angle of the pattern (QVGA, :data:`NAO_SEARCH_RESOLUTION`); the
    IP camera's fixed view (VGA), rasterised once per episode and re-exposed with fresh sensor
    noise at every view. Every random draw comes from ``setup.seed``: same setup, same views.

    Parameters
    ----------
    setup : EpisodeSetup
    pattern : SearchPattern
        Default :func:`nao_fusion.sim.robot.default_search_pattern`.
    keep_images : bool
        Keep every view's images (for the animation); False keeps only detections.
    cameras_used : tuple of str
        ``("nao",)`` skips the IP camera.
    """
    if not isinstance(setup, EpisodeSetup):
        raise TypeError(f"setup: expected EpisodeSetup, got {type(setup).__name__}")
    unknown = set(cameras_used) - {"nao", "ip"}
    if unknown or "nao" not in cameras_used:
        raise ValueError(f"cameras_used: expected ('nao',) or ('nao', 'ip'), got {cameras_used!r}")
    pattern = pattern or default_search_pattern()
    system = rulebases.load("hsv")
    head = NaoHead()
    scene = setup.scene
    ip_cam = _resized(IP_WATCHER, IP_SEARCH_RESOLUTION)
    # the IP camera is still and so is the room: one raster and one exposure per episode,
    # fresh sensor noise at every view (the same images as apply_sensor on the raster)
    ip_exposure = None
    if "ip" in cameras_used:
        ip_exposure = cameras.expose(scenes.raster(scene, ip_cam).radiance, ip_cam.sensor)
    times = pattern.times_s()
    views = []
    try:
        for k, (yaw, pitch) in enumerate(pattern.angles_deg):
            view = View(k, yaw, pitch, float(times[k]))
            nao_cam = _nao_search_camera(head, yaw, pitch)
            frame = scenes.render(scene, nao_cam, _seeds(setup.seed, 1, k))
            view.detections += _detect(
                frame.image, nao_cam, k, system, hough_for(nao_cam.intrinsics.width)
            )
            if keep_images:
                view.images["nao"] = frame.image
            if ip_exposure is not None:
                rng = np.random.default_rng(_seeds(setup.seed, 2, k))
                ip_image = cameras.apply_sensor_noise(ip_exposure, ip_cam.sensor, rng)
                view.detections += _detect(
                    ip_image, ip_cam, k, system, hough_for(ip_cam.intrinsics.width)
                )
                if keep_images:
                    view.images["ip"] = ip_image
            views.append(view)
    finally:
        head.close()
    return views


def decide(
    setup: EpisodeSetup,
    views: list[View],
    method: Method,
    *,
    tau: float = TAU,
    forgetting: float = FORGETTING,
    reliability: dict | None = None,
) -> MethodTrace:
    """Replay the views in order with one method; stop at the first view where a track's
    fused BetP of the requested colour reaches ``tau``.

    Parameters
    ----------
    setup : EpisodeSetup
    views : list of View
        From :func:`observe`.
    method : Method
    tau : float
        BetP threshold in (0, 1].
    forgetting : float
        λ in (0, 1]: the reliability of a view ``a`` views old is multiplied by λ^a.
    reliability : dict
        Camera → discount reliability (default :data:`DISCOUNT_RELIABILITY`).
    """
    traces = decide_taus(
        setup, views, method, taus=(tau,), forgetting=forgetting, reliability=reliability
    )
    return traces[float(tau)]


def decide_taus(
    setup: EpisodeSetup,
    views: list[View],
    method: Method,
    *,
    taus: tuple[float, ...] = TAUS,
    forgetting: float = FORGETTING,
    reliability: dict | None = None,
) -> dict[float, MethodTrace]:
    """:func:`decide` at every threshold of ``taus`` from one replay of the views.

    The fused BetP after each view does not depend on τ, only where the search stops does:
    the views are replayed once, until the largest τ is reached or the pattern ends, and
    each τ's trace is the prefix up to its own first view at or above τ (the same traces as
    :func:`decide` at each τ separately, docs/design.md §4.44).

    Returns
    -------
    dict
        τ (float) → :class:`MethodTrace`.
    """
    if not isinstance(method, Method):
        raise TypeError(f"method: expected Method, got {type(method).__name__}")
    traces = decide_rules(
        setup,
        views,
        method.cameras,
        (method.rule,),
        taus=taus,
        forgetting=forgetting,
        reliability=reliability,
    )
    return traces[method.rule]


def decide_rules(
    setup: EpisodeSetup,
    views: list[View],
    cameras_used: tuple[str, ...],
    rules: tuple[str, ...] = RULES,
    *,
    taus: tuple[float, ...] = TAUS,
    forgetting: float = FORGETTING,
    reliability: dict | None = None,
) -> dict[str, dict[float, MethodTrace]]:
    """:func:`decide_taus` for every rule of ``rules`` on one camera set, from one replay.

    The association of detections into tracks and their discounting do not depend on the
    rule: they are done once per view for all rules, and only the combination is done per
    rule (while that rule still searches). The traces are those of :func:`decide_taus` for
    each method ``Method(cameras_used, rule)`` alone (docs/design.md §4.44).

    Returns
    -------
    dict
        rule → τ (float) → :class:`MethodTrace`.
    """
    taus = tuple(float(t) for t in taus)
    if not taus:
        raise ValueError("taus: expected at least one BetP threshold")
    for tau in taus:
        if not 0 < tau <= 1:
            raise ValueError(f"tau: expected a BetP threshold in (0, 1], got {tau!r}")
    if not 0 < forgetting <= 1:
        raise ValueError(f"forgetting: expected λ in (0, 1], got {forgetting!r}")
    cameras_used = tuple(cameras_used)
    if cameras_used not in CAMERA_SETS.values():
        raise ValueError(
            f"cameras_used: expected one of {tuple(CAMERA_SETS.values())}, got {cameras_used!r}"
        )
    rules = tuple(rules)
    if not rules:
        raise ValueError("rules: expected at least one combination rule")
    reliability = dict(DISCOUNT_RELIABILITY if reliability is None else reliability)
    for rule in rules:
        if rule in CAUTIOUS_RULES:
            dogmatic = {c: r for c, r in reliability.items() if c in cameras_used and r >= 1}
            if dogmatic:
                raise ValueError(
                    f"reliability: the {rule} rule needs masses with m(Ω) > 0, which a "
                    f"reliability of 1 does not guarantee (got {dogmatic}); docs/design.md §4.41"
                )
    target = colours.colour_index(setup.requested)
    tracker = _Tracker(cameras_used, reliability, forgetting, GATE_M)
    betps: dict[str, list[np.ndarray]] = {rule: [] for rule in rules}
    positions: list[np.ndarray] = []
    stops: dict[str, dict[float, int]] = {rule: {} for rule in rules}
    searching = list(dict.fromkeys(rules))
    for view in views:
        if not searching:
            break
        tracker.add(view.detections)
        sources = tracker.sources(view.index)
        positions.append(
            np.array([tracker.position(i) for i in range(len(tracker.tracks))]).reshape(-1, 2)
        )
        for rule in searching:
            betp = _fused_betp(sources, rule)
            betps[rule].append(betp)
            best = betp[:, target].max() if betp.shape[0] else -np.inf
            for tau in taus:
                if tau not in stops[rule] and best >= tau:
                    stops[rule][tau] = len(betps[rule]) - 1
        searching = [rule for rule in searching if len(stops[rule]) < len(set(taus))]
    out: dict[str, dict[float, MethodTrace]] = {}
    for rule in rules:
        out[rule] = {}
        for tau in taus:
            trace = MethodTrace(Method(cameras_used, rule))
            k = stops[rule].get(tau, len(views) - 1)
            trace.betp = betps[rule][: k + 1]
            trace.positions = positions[: k + 1]
            if tau in stops[rule]:
                trace.stop_view = views[k].index
                trace.chosen = int(np.argmax(betps[rule][k][:, target]))
            else:
                trace.stop_view = len(views) - 1
            out[rule][tau] = trace
    return out


def run_episode(
    setup: EpisodeSetup,
    *,
    method_list: tuple[Method, ...] | None = None,
    pattern: SearchPattern | None = None,
    tau: float = TAU,
    forgetting: float = FORGETTING,
    reliability: dict | None = None,
    keep_images: bool = False,
) -> EpisodeResult:
    """:func:`observe` the whole pattern once, then :func:`decide` with every method.

    Every method sees the same views (the comparison is paired); a method that stops at view
    k has used views 0…k only.
    """
    method_list = methods() if method_list is None else tuple(method_list)
    pattern = pattern or default_search_pattern()
    used = ("nao", "ip") if any("ip" in m.cameras for m in method_list) else ("nao",)
    views = observe(setup, pattern, keep_images=keep_images, cameras_used=used)
    traces = {
        m.label: decide(setup, views, m, tau=tau, forgetting=forgetting, reliability=reliability)
        for m in method_list
    }
    return EpisodeResult(setup, pattern, views, traces, tau)


# --------------------------------------------------------------------------------------------
# The answer
# --------------------------------------------------------------------------------------------


def centre_on(setup: EpisodeSetup, position_xy, seed_key: int = 3) -> dict:
    """Turn the head to centre the floor point ``position_xy``, look again, measure the ball.

    The head angles come from :meth:`NaoHead.look_at`; one VGA view is rendered; the
    detection nearest the image centre gives the ball's floor position from the camera
    geometry (:func:`floor_position`), else the tracked position is kept.

    Returns
    -------
    dict
        ``yaw_deg``, ``pitch_deg``, ``image`` (VGA RGB), ``detection`` (Detection or None),
        ``position_m`` (x, y).
    """
    head = NaoHead()
    try:
        xy = np.asarray(position_xy, dtype=float)
        yaw, pitch = head.look_at((xy[0], xy[1], BALL_RADIUS_M))
        cam = head.camera(yaw, pitch)
    finally:
        head.close()
    frame = scenes.render(setup.scene, cam, _seeds(setup.seed, seed_key))
    dets = _detect(frame.image, cam, -1, rulebases.load("hsv"), hough_for(cam.intrinsics.width))
    k = cam.intrinsics
    det = None
    if dets:
        det = min(dets, key=lambda d: (d.u - k.cx) ** 2 + (d.v - k.cy) ** 2)
        if np.hypot(det.x - xy[0], det.y - xy[1]) > GATE_M:
            det = None
    position = (det.x, det.y) if det is not None else (float(xy[0]), float(xy[1]))
    return {
        "yaw_deg": yaw,
        "pitch_deg": pitch,
        "image": frame.image,
        "detection": det,
        "position_m": position,
    }


def answer_text(colour: str, position_xy=None) -> str:
    """What the robot says: where the ball is, or that it could not find it.

    Distance on the floor from the robot, rounded to 0.1 m; "straight ahead" within ±10° of
    the robot's heading, else "on the left" / "on the right" (our wording, after thesis
    §2.1.2's "answers").

    Examples
    --------
    >>> answer_text("purple", (1.6, 0.8))
    'I found the purple ball, 1.8 metres ahead, on the left.'
    >>> answer_text("pink")
    'I could not find the pink ball.'
    """
    colours.colour_index(colour)
    if position_xy is None:
        return f"I could not find the {colour} ball."
    try:
        x, y = (float(v) for v in position_xy)
    except (TypeError, ValueError):
        raise TypeError(
            f"position_xy: expected (x, y) in metres or None, got {position_xy!r}"
        ) from None
    if not (np.isfinite(x) and np.isfinite(y)):
        raise ValueError(f"position_xy: expected finite (x, y) in metres, got {position_xy!r}")
    distance = float(np.hypot(x, y))
    bearing = float(np.degrees(np.arctan2(y, x)))
    if abs(bearing) <= 10:
        where = f"{distance:.1f} metres straight ahead"
    else:
        where = f"{distance:.1f} metres ahead, on the {'left' if bearing > 0 else 'right'}"
    return f"I found the {colour} ball, {where}."


#: What the robot says when a command is below the confidence threshold and it may ask again.
ASK_AGAIN = "Sorry, I did not understand. Please say it again."

#: What the robot says after the last attempt was below the threshold too.
GIVE_UP = "I did not understand."


def listen(utterances, recogniser=None) -> tuple[recognition.Recognition, list[dict]]:
    """Hear the command, asking again while it is below the confidence threshold.

    Thesis §2.1.2 and Appendix B.1: the command of highest confidence is kept; our reading
    of "below a confidence threshold, ask again rather than guess" (docs/design.md §4.42):
    every utterance is one attempt, in order; an attempt whose recognition is not accepted
    (:attr:`nao_fusion.speech.recognition.Recognition.accepted`) is answered with
    :data:`ASK_AGAIN` while utterances remain, and the last one with :data:`GIVE_UP`. The
    first accepted attempt ends the dialogue (later utterances are not heard).

    Parameters
    ----------
    utterances : sequence
        The successive attempts: WAV paths, or ``(rate, samples)`` pairs.
    recogniser : Recogniser, optional
        Default :class:`nao_fusion.speech.recognition.Recogniser` (its own seed: the same
        audio gives the same attempts).

    Returns
    -------
    recognition : Recognition
        The accepted one, else the last attempt's.
    attempts : list of dict
        Per attempt: ``attempt`` (1-based), ``source`` (the WAV's file name, or null),
        ``text``, ``colour``, ``confidence``, ``accepted``, ``reply`` (what the robot said
        then: :data:`ASK_AGAIN`, :data:`GIVE_UP`, or null when it went searching).

    Raises
    ------
    ValueError
        No utterance.
    """
    utterances = list(utterances)
    if not utterances:
        raise ValueError("utterances: expected at least one attempt (a WAV or (rate, samples))")
    recogniser = recognition.Recogniser() if recogniser is None else recogniser
    attempts: list[dict] = []
    heard = None
    for k, utterance in enumerate(utterances, start=1):
        if isinstance(utterance, tuple):
            rate, samples = utterance
            heard, source = recogniser.recognise(samples, rate), None
        else:
            heard, source = recogniser.recognise_wav(utterance), Path(utterance).name
        last = k == len(utterances)
        reply = None if heard.accepted else (GIVE_UP if last else ASK_AGAIN)
        attempts.append({"attempt": k, "source": source, **heard.as_dict(), "reply": reply})
        if heard.accepted:
            break
    return heard, attempts


# --------------------------------------------------------------------------------------------
# Many episodes
# --------------------------------------------------------------------------------------------

#: Columns of :func:`episodes_table`.
EPISODE_COLUMNS = (
    "episode",
    "method",
    "cameras",
    "rule",
    "tau",
    "requested",
    "present",
    "n_balls",
    "lighting",
    "found",
    "correct",
    "wrong_ball",
    "success",
    "views",
    "time_s",
    "position_error_m",
    "betp_requested",
)


def _checked_episodes(episodes) -> pd.DataFrame:
    """``episodes`` checked before any work: a non-empty table with the columns of
    :data:`EPISODE_COLUMNS` (:func:`run_episodes`, :func:`episodes_table`)."""
    if not isinstance(episodes, pd.DataFrame):
        raise TypeError(
            f"episodes: expected the DataFrame of run_episodes, got {type(episodes).__name__}"
        )
    missing = [c for c in EPISODE_COLUMNS if c not in episodes.columns]
    if missing or episodes.empty:
        raise ValueError(
            "episodes: expected the rows of run_episodes (columns "
            f"{list(EPISODE_COLUMNS)}), got {len(episodes)} rows"
            + (f" without {missing}" if missing else "")
        )
    return episodes


def episode_rows(result: EpisodeResult) -> list[dict]:
    """One row per method of an episode (the columns of :data:`EPISODE_COLUMNS`).

    ``correct``: a ball was chosen and it is the requested one (its fused position within
    :data:`GATE_M` of the true ball); ``wrong_ball``: a ball was chosen and it is not;
    ``success``: correct when the colour is in the room, "could not find it" when it is not;
    ``views`` and ``time_s``: the views used and the simulated time when the method stopped;
    ``position_error_m``: distance between the chosen track and the true ball (NaN if none).
    """
    setup = result.setup
    target = setup.target()
    times = result.pattern.times_s()
    k_req = colours.colour_index(setup.requested)
    rows = []
    for label, trace in result.traces.items():
        error = np.nan
        betp_req = np.nan
        correct = False
        if trace.found:
            pos = trace.positions[trace.stop_view][trace.chosen]
            betp_req = float(trace.betp[trace.stop_view][trace.chosen, k_req])
            if target is not None:
                error = float(np.hypot(*(pos - np.asarray(target.position))))
                correct = error <= GATE_M
        rows.append(
            {
                "episode": setup.seed,
                "method": label,
                "cameras": "+".join(trace.method.cameras),
                "rule": trace.method.rule,
                "tau": result.tau,
                "requested": setup.requested,
                "present": setup.present,
                "n_balls": len(setup.scene.balls),
                "lighting": setup.scene.lighting.name,
                "found": trace.found,
                "correct": correct,
                "wrong_ball": trace.found and not correct,
                "success": correct if setup.present else not trace.found,
                "views": trace.stop_view + 1,
                "time_s": float(times[trace.stop_view]),
                "position_error_m": error,
                "betp_requested": betp_req,
            }
        )
    return rows


def _episode_rows_of_seed(item: tuple[int, tuple[float, ...]]) -> list[dict]:
    seed, taus = item
    setup = episode_setup(seed)
    views = observe(setup)
    per_method = {}
    for cams in CAMERA_SETS.values():
        for rule, by_tau in decide_rules(setup, views, cams, RULES, taus=taus).items():
            per_method[Method(cams, rule).label] = by_tau
    rows = []
    for tau in taus:
        traces = {label: by_tau[tau] for label, by_tau in per_method.items()}
        result = EpisodeResult(setup, default_search_pattern(), views, traces, tau)
        rows += episode_rows(result)
    return rows


def run_episodes(
    seeds, *, taus: tuple[float, ...] = TAUS, jobs: int | None = None, progress: bool = False
) -> pd.DataFrame:
    """:func:`episode_rows` of every seed, every method and every τ of ``taus``.

    Each episode is observed once (:func:`observe`) and replayed for every (method, τ); the
    work is spread over ``jobs`` worker processes, and the result does not depend on
    ``jobs`` (each episode carries its own seeds).
    """
    from nao_fusion.data.registry import run_jobs

    taus = tuple(float(t) for t in taus)
    items = [(int(s), taus) for s in seeds]
    rows = run_jobs(
        _episode_rows_of_seed, items, jobs=jobs, progress=progress, desc="episodes", unit="ep"
    )
    return episodes_table([r for group in rows for r in group])


def at_tau(episodes: pd.DataFrame, tau: float = TAU) -> pd.DataFrame:
    """The rows of ``episodes`` at the threshold ``tau`` (one per episode × method).

    :func:`run_episodes` gives every τ of a sweep; the main table
    (``08_find_ball_episodes``) holds :data:`TAU` only, the sweep is summarised on its own
    (:func:`summary_table` over all τ, the table ``08_tau_sweep``).

    Raises
    ------
    ValueError
        ``tau`` is not one of the thresholds of ``episodes``.
    """
    episodes = _checked_episodes(episodes)
    taus = np.unique(episodes["tau"].to_numpy(float))
    match = np.isclose(episodes["tau"].to_numpy(float), float(tau))
    if not match.any():
        raise ValueError(
            f"tau: expected one of the episodes' thresholds {taus.tolist()}, got {tau!r}"
        )
    return episodes[match].reset_index(drop=True)


def episodes_table(rows: list[dict]) -> pd.DataFrame:
    """The episode rows as a DataFrame with the columns of :data:`EPISODE_COLUMNS`, rounded."""
    table = pd.DataFrame(rows, columns=list(EPISODE_COLUMNS))
    for column in ("time_s", "position_error_m", "betp_requested"):
        table[column] = table[column].astype(float).round(4)
    return table.sort_values(["tau", "episode", "method"], kind="stable").reset_index(drop=True)


def summary_table(episodes: pd.DataFrame, *, n_boot: int = 2000, seed: int = 0) -> pd.DataFrame:
    """Per method: success, wrong-ball and found rates, views and time to a decision.

    Rates with percentile bootstrap intervals over episodes
    (:func:`nao_fusion.evaluation.statistics.bootstrap_interval`): ``success`` over all
    episodes, ``correct`` over episodes whose colour is in the room, ``wrong_ball`` over all
    episodes, ``false_find`` over episodes whose colour is not in the room; ``views`` and
    ``time_s`` means over the episodes where the method chose a ball.

    Returns
    -------
    DataFrame
        One row per (τ, method, metric): ``tau``, ``method``, ``cameras``, ``rule``, ``metric``,
        ``value``, ``ci_low``, ``ci_high``, ``n``.
    """
    rows = []
    episodes = _checked_episodes(episodes)
    for (tau, label), group in episodes.groupby(["tau", "method"], sort=False):
        present = group["present"].to_numpy(bool)
        found = group["found"].to_numpy(bool)
        metrics = {
            "success": (group["success"].to_numpy(float), np.ones(len(group), bool)),
            "correct_when_present": (group["correct"].to_numpy(float), present),
            "wrong_ball": (group["wrong_ball"].to_numpy(float), np.ones(len(group), bool)),
            "false_find_when_absent": (found.astype(float), ~present),
            "views_to_decision": (group["views"].to_numpy(float), found),
            "time_to_decision_s": (group["time_s"].to_numpy(float), found),
        }
        for name, (values, mask) in metrics.items():
            v = values[mask]
            low, high = statistics.bootstrap_interval(v[:, None], n_boot=n_boot, seed=seed)
            rows.append(
                {
                    "tau": tau,
                    "method": label,
                    "cameras": group["cameras"].iloc[0],
                    "rule": group["rule"].iloc[0],
                    "metric": name,
                    "value": float(v.mean()) if v.size else np.nan,
                    "ci_low": float(low[0]),
                    "ci_high": float(high[0]),
                    "n": int(v.size),
                }
            )
    return pd.DataFrame(rows)


def summary_cells(summary: pd.DataFrame, digits: int = 3) -> pd.DataFrame:
    """:func:`summary_table` at one τ as one row per method and one column per metric, each
    cell ``"value [low, high]"``; ``"none (n = 0)"`` where no episode counts (the views and
    time to a decision of a method that never decided), which has no value to print.

    Returns
    -------
    DataFrame
        A ``method`` column, then the metrics; methods and metrics in sorted order.
    """
    needed = {"tau", "method", "metric", "value", "ci_low", "ci_high", "n"}
    if not isinstance(summary, pd.DataFrame) or not needed <= set(summary.columns):
        raise ValueError(f"summary: expected the table of summary_table (columns {sorted(needed)})")
    taus = np.unique(summary["tau"].to_numpy(float))
    if taus.size != 1:
        raise ValueError(f"summary: expected the rows of one τ (at_tau), got τ {taus.tolist()}")
    cells = [
        interval_text(r.value, r.ci_low, r.ci_high, digits) if r.n > 0 else "none (n = 0)"
        for r in summary.itertuples(index=False)
    ]
    wide = summary.assign(cell=cells).pivot_table(
        index="method", columns="metric", values="cell", aggfunc="first"
    )
    return wide.rename_axis(columns=None).reset_index()


#: The metrics of the paired comparisons, and the direction that is better.
_PAIRED_METRICS: dict[str, int] = {"success": +1, "wrong_ball": -1}


def _paired_comparison(
    episodes: pd.DataFrame,
    *,
    column: str,
    a: str,
    b: str,
    within: tuple[str, ...],
    judge,
    n_boot: int,
    seed: int,
) -> pd.DataFrame:
    """``a`` against ``b`` (values of ``column``) on the same episodes, per group of ``within``.

    For each metric of :data:`_PAIRED_METRICS`, the paired bootstrap of the difference of
    rates a − b over the episodes both were run on
    (:func:`nao_fusion.evaluation.statistics.paired_difference`, the same resample for both);
    ``n_differ`` counts the episodes where the two differ; ``judge(metric, difference)`` gives
    the verdict.
    """
    rows = []
    episodes = _checked_episodes(episodes)
    for key in sorted(set(zip(*(episodes[c] for c in within), strict=True))):
        mask = np.logical_and.reduce(
            [(episodes[c] == k).to_numpy() for c, k in zip(within, key, strict=True)]
        )
        here = episodes[mask]
        side_a = here[here[column] == a]
        side_b = here[here[column] == b]
        if side_a.empty or side_b.empty:
            continue
        side_a = side_a.set_index("episode")
        side_b = side_b.set_index("episode").loc[side_a.index]
        for metric in _PAIRED_METRICS:
            va, vb = side_a[metric].to_numpy(float), side_b[metric].to_numpy(float)
            d = statistics.paired_difference(va, vb, n_boot=n_boot, seed=seed)
            rows.append(
                {
                    **dict(zip(within, key, strict=True)),
                    "metric": metric,
                    "value": d.value,
                    "ci_low": d.ci_low,
                    "ci_high": d.ci_high,
                    "n": d.n,
                    "n_differ": int(np.sum(va != vb)),
                    "verdict": judge(metric, d),
                }
            )
    return pd.DataFrame(rows)


def fusion_gain(episodes: pd.DataFrame, *, n_boot: int = 2000, seed: int = 0) -> pd.DataFrame:
    """NAO + IP against NAO alone, per rule: paired bootstrap of the success difference.

    Returns
    -------
    DataFrame
        ``tau``, ``rule``, ``metric`` (``success``, ``wrong_ball``), ``value`` (fused − NAO alone),
        ``ci_low``, ``ci_high``, ``n``, ``n_differ`` (episodes where the two differ),
        ``verdict`` on "fusion is better" (:func:`nao_fusion.evaluation.statistics.verdict`).
    """

    def judge(metric: str, d) -> str:
        better = (d.ci_low, d.ci_high) if _PAIRED_METRICS[metric] > 0 else (-d.ci_high, -d.ci_low)
        return statistics.verdict(*better)

    return _paired_comparison(
        episodes,
        column="cameras",
        a="nao+ip",
        b="nao",
        within=("tau", "rule"),
        judge=judge,
        n_boot=n_boot,
        seed=seed,
    )


def rule_comparison(
    episodes: pd.DataFrame,
    rule: str = "cautious",
    against: str = "dempster",
    *,
    n_boot: int = 2000,
    seed: int = 0,
) -> pd.DataFrame:
    """``rule`` against ``against`` on the same episodes (same rooms, same views), per camera set.

    The same paired bootstrap as :func:`fusion_gain` (docs/design.md §4.41). The verdict is
    two-sided: ``"<rule> better"`` or ``"<against> better"`` when the interval of the
    difference excludes 0 (better: a higher success rate, a lower wrong-ball rate), else
    ``"inconclusive"`` — an interval that holds 0 cannot tell the rules apart at this n.

    Returns
    -------
    DataFrame
        ``rule``, ``against``, ``tau``, ``cameras``, ``metric`` (``success``, ``wrong_ball``),
        ``value`` (``rule`` − ``against``), ``ci_low``, ``ci_high``, ``n``, ``n_differ``,
        ``verdict``.

    Raises
    ------
    ValueError
        ``rule`` or ``against`` is not a rule of the episodes.
    """
    present = set(_checked_episodes(episodes)["rule"])
    for name, value in (("rule", rule), ("against", against)):
        if value not in present:
            raise ValueError(
                f"{name}: expected a rule of the episodes {sorted(present)}, got {value!r}"
            )

    def judge(metric: str, d) -> str:
        if d.ci_low <= 0 <= d.ci_high:
            return "inconclusive"
        higher = d.ci_low > 0
        return f"{rule if higher == (_PAIRED_METRICS[metric] > 0) else against} better"

    table = _paired_comparison(
        episodes,
        column="rule",
        a=rule,
        b=against,
        within=("tau", "cameras"),
        judge=judge,
        n_boot=n_boot,
        seed=seed,
    )
    table.insert(0, "against", against)
    table.insert(0, "rule", rule)
    return table


def _r(value, digits: int = 4):
    return None if value is None else round(float(value), digits)


def quick_search_pattern() -> SearchPattern:
    """The far row of :func:`nao_fusion.sim.robot.default_search_pattern` only (4 views)."""
    full = default_search_pattern()
    return SearchPattern(full.angles_deg[:4], full.speed_deg_s, full.dwell_s)


def episode_record(
    result: EpisodeResult,
    method_label: str,
    *,
    answer: dict | None,
    text: str,
    recognised: dict | None = None,
    attempts: list[dict] | None = None,
) -> dict:
    """The JSON record of a demonstrated episode (``episode.json``).

    Keys: ``seed``, ``requested``, ``recognised`` (``{text, colour, confidence, accepted}``
    or null), ``attempts`` (every spoken attempt, :func:`listen`; null without speech),
    ``method``, ``tau``, ``found``, ``views`` (views used), ``time_s``, ``position_m``
    ([x, y] or null), ``distance_m``, ``bearing_deg``, ``answer`` (the text spoken),
    ``truth`` (the balls, the light, the position error), ``view_log`` (per view: head
    angles, time, detections, best BetP of the requested colour). Floats rounded to 4 digits.
    """
    setup = result.setup
    trace = result.traces[method_label]
    k_req = colours.colour_index(setup.requested)
    position = answer["position_m"] if (answer is not None and trace.found) else None
    target = setup.target()
    error = None
    if position is not None and target is not None:
        error = float(np.hypot(position[0] - target.position[0], position[1] - target.position[1]))
    log = []
    for view, betp in zip(result.views[: trace.stop_view + 1], trace.betp, strict=False):
        log.append(
            {
                "view": view.index,
                "yaw_deg": _r(view.yaw_deg, 2),
                "pitch_deg": _r(view.pitch_deg, 2),
                "time_s": _r(view.time_s, 3),
                "detections": [
                    {
                        "camera": d.camera,
                        "u": _r(d.u, 1),
                        "v": _r(d.v, 1),
                        "r": _r(d.r, 1),
                        "x_m": _r(d.x),
                        "y_m": _r(d.y),
                        "sugeno_y": None if not np.isfinite(d.y_sugeno) else _r(d.y_sugeno),
                    }
                    for d in view.detections
                    if d.camera in trace.method.cameras
                ],
                "best_betp_requested": _r(betp[:, k_req].max()) if betp.shape[0] else None,
            }
        )
    return {
        "seed": setup.seed,
        "requested": setup.requested,
        "recognised": recognised,
        "attempts": attempts,
        "method": method_label,
        "tau": result.tau,
        "found": trace.found,
        "views": trace.stop_view + 1,
        "time_s": _r(result.pattern.times_s()[trace.stop_view], 3),
        "position_m": None if position is None else [_r(position[0]), _r(position[1])],
        "distance_m": None if position is None else _r(np.hypot(*position), 3),
        "bearing_deg": None
        if position is None
        else _r(np.degrees(np.arctan2(position[1], position[0])), 2),
        "answer": text,
        "truth": {
            "balls": [
                {"colour": b.colour, "x_m": _r(b.position[0]), "y_m": _r(b.position[1])}
                for b in setup.scene.balls
            ],
            "lighting": setup.scene.lighting.name,
            "requested_present": setup.present,
            "position_error_m": _r(error),
        },
        "view_log": log,
    }
