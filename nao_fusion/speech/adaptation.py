"""Speaker adaptation of PocketSphinx's acoustic model: one global MLLR transform of its means.

Thesis: not available (ALSpeechRecognition is closed). Maximum-likelihood linear regression
(Leggetter & Woodland, "Maximum likelihood linear regression for speaker adaptation of
continuous density hidden Markov models", Computer Speech and Language 9(2), 1995) moves every
Gaussian mean of the model by one affine map per feature stream, μ' = A μ + b, the map that
makes a speaker's adaptation utterances most likely. PocketSphinx applies such a map when a
decoder is made with ``mllr=FILE`` (:meth:`MllrTransform.write`); it has no way to estimate
one, and SphinxTrain, which has, is not on PyPI. This module estimates it (docs/design.md
§4.56):

1. :func:`align` decodes an utterance with PocketSphinx's forced alignment of its text and
   reads back, from PocketSphinx itself, the cepstra its front end computed (``mfclogdir``),
   the cepstral mean it subtracted, and the senone of every frame;
2. :func:`features` turns the cepstra into the model's features as PocketSphinx does
   (``-feat 1s_c_d_dd``: cepstra, their differences over ±2 frames and the second
   differences, one stream each, after the cepstral mean is subtracted);
3. :meth:`MllrStatistics.of_alignment` accumulates, for every Gaussian of every codebook, its
   occupancy and its occupancy-weighted sum of observations given the aligned senone (the E
   step; sufficient statistics, additive over utterances);
4. :meth:`MllrStatistics.transform` solves, row by row, the weighted least-squares problem of
   Leggetter & Woodland's eq. for diagonal covariances (the M step).

Two refinements of the means beyond one global transform are here too, measured and not
adopted (docs/design.md §4.56; ``tools/speech_adaptation_levers.py``): a transform per broad
phonetic class of codebooks (:func:`class_means`, :data:`BROAD_CLASSES`) and maximum a
posteriori means (:meth:`MllrStatistics.map_means`). PocketSphinx applies only one global
transform (``-mllr``), so such means are decoded from a copy of the model
(:func:`write_model`, ``Recogniser(model=...)``).

The model read (:class:`AcousticModel`) is the wheel's US-English semi-continuous model
(phonetically tied mixtures: one codebook of 128 Gaussians per base phone and stream, a senone
is a weight vector over its base phone's codebook). Its senone scores computed here agree with
PocketSphinx's own (``tests/test_adaptation.py``, against the scores PocketSphinx writes with
``senlogdir``).
"""

from __future__ import annotations

import functools
import os
import struct
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.special import logsumexp

from nao_fusion.core.scalars import is_real_number

__all__ = [
    "BROAD_CLASSES",
    "AcousticModel",
    "Alignment",
    "MllrStatistics",
    "MllrTransform",
    "align",
    "broad_classes",
    "class_means",
    "features",
    "model_digest",
    "write_model",
]

#: PocketSphinx's senone scores and 8-bit mixture weights are log-base-1.0001 values shifted
#: right by 10 bits: one unit in nats.
NATS_PER_SENONE_UNIT = 1024 * np.log(1.0001)

#: Cepstra per frame, and feature streams of ``1s_c_d_dd`` (cepstra, deltas, double deltas).
CEPSTRA = 13
STREAMS = 3

#: PocketSphinx's default variance floor (``-varfloor``).
VARIANCE_FLOOR = 1e-4


def model_dir() -> Path:
    """The directory of the wheel's US-English acoustic model."""
    import pocketsphinx

    return Path(pocketsphinx.get_model_path()) / "en-us" / "en-us"


# --------------------------------------------------------------------------------------------
# The acoustic model
# --------------------------------------------------------------------------------------------


def _s3_gaussians(path: Path) -> np.ndarray:
    """A SphinxTrain ``means`` or ``variances`` file: (n_codebook, n_stream, n_density, 13)."""
    data = path.read_bytes()
    end = data.find(b"endhdr\n")
    if not data.startswith(b"s3\n") or end < 0:
        raise ValueError(f"{path.name}: expected a SphinxTrain s3 parameter file")
    offset = end + len(b"endhdr\n")
    (magic,) = struct.unpack_from("<I", data, offset)
    if magic != 0x11223344:
        raise ValueError(f"{path.name}: expected little-endian parameters, magic {magic:#x}")
    n_codebook, n_stream, n_density = struct.unpack_from("<3i", data, offset + 4)
    veclen = struct.unpack_from(f"<{n_stream}i", data, offset + 16)
    if n_stream != STREAMS or set(veclen) != {CEPSTRA}:
        raise ValueError(f"{path.name}: expected {STREAMS} streams of {CEPSTRA}, got {veclen}")
    offset += 16 + 4 * n_stream
    (n_values,) = struct.unpack_from("<i", data, offset)
    shape = (n_codebook, n_stream, n_density, CEPSTRA)
    if n_values != np.prod(shape):
        raise ValueError(f"{path.name}: expected {np.prod(shape)} values, got {n_values}")
    return np.frombuffer(data, "<f4", n_values, offset + 4).reshape(shape).astype(np.float64)


def _s3_gaussians_bytes(values: np.ndarray) -> bytes:
    """:func:`_s3_gaussians`'s format for ``values`` (n_codebook, 3, n_density, 13), written
    without a checksum (PocketSphinx checks one only where the header declares it)."""
    values = np.asarray(values, dtype=np.float64)
    if values.ndim != 4 or values.shape[1] != STREAMS or values.shape[3] != CEPSTRA:
        raise ValueError(
            f"means: expected shape (n_codebook, {STREAMS}, n_density, {CEPSTRA}), "
            f"got {values.shape}"
        )
    if not np.all(np.isfinite(values)):
        raise ValueError("means: expected finite values")
    n_codebook, _, n_density, _ = values.shape
    start, end = b"s3\nversion 1.0\n", b"endhdr\n"
    header = start + b" " * (-(len(start) + len(end)) % 4) + end  # the values 4-byte aligned
    sizes = [0x11223344, n_codebook, STREAMS, n_density, *[CEPSTRA] * STREAMS, values.size]
    return header + np.array(sizes, "<u4").tobytes() + values.astype("<f4").tobytes()


def _mixture_log_weights(path: Path, n_density: int) -> np.ndarray:
    """``sendump``: 8-bit mixture weights, as log weights (nats), (n_stream, n_density, n_sen)."""
    data = path.read_bytes()
    offset = 0
    while True:  # the header: length-prefixed strings, ended by a zero length
        (n,) = struct.unpack_from("<i", data, offset)
        offset += 4 + n
        if n == 0:
            break
    rows, n_senone = struct.unpack_from("<2i", data, offset)
    offset += 8
    if rows != n_density or len(data) - offset != STREAMS * n_density * n_senone:
        raise ValueError(f"{path.name}: expected uncompressed 8-bit weights of {n_density} rows")
    q = np.frombuffer(data, np.uint8, STREAMS * n_density * n_senone, offset)
    return -q.reshape(STREAMS, n_density, n_senone).astype(np.float64) * NATS_PER_SENONE_UNIT


def _read_mdef(path: Path) -> tuple[np.ndarray, tuple[str, ...]]:
    """The binary model definition's senone → base phone (= codebook), (n_senone,), and its
    base phones' names in codebook order (``+NSN+``, ``AA``, …).

    As PocketSphinx's ``bin_mdef_read``: each phone's senone sequence maps its senones to the
    phone's base phone, the first phone that names a senone wins.
    """
    data = path.read_bytes()
    if data[:4] != b"BMDF":
        raise ValueError(f"{path.name}: expected a little-endian binary model definition")
    (header,) = struct.unpack_from("<i", data, 8)
    offset = 12 + header
    n_ci, n_phone, n_emit, _, n_senone, _, n_sseq, _, n_tree, _ = struct.unpack_from(
        "<10i", data, offset
    )
    offset += 40
    start = offset
    names = []
    for _ in range(n_ci):  # the base phones' names, each ended by a zero byte
        end = data.index(b"\0", offset)
        names.append(data[offset:end].decode("ascii"))
        offset = end + 1
    offset = start + ((offset - start + 3) & ~3)
    offset += 8 * n_tree  # the context tree (int16 ctx, int16 n_down, int32 down)
    entry = np.dtype([("ssid", "<i4"), ("tmat", "<i4"), ("info", "u1", 4)])
    phones = np.frombuffer(data, entry, n_phone, offset)
    offset += entry.itemsize * n_phone + 4  # then the size of the senone sequences
    sseq = np.frombuffer(data, "<u2", n_sseq * n_emit, offset).reshape(n_sseq, n_emit)
    index = np.arange(n_phone)
    base = np.where(index < n_ci, index, phones["info"][:, 1])  # a triphone's base phone
    senones = sseq[phones["ssid"]].ravel()
    bases = np.repeat(base, n_emit)
    codebook = np.full(n_senone, -1)
    codebook[senones[::-1]] = bases[::-1]  # reversed: the first assignment is the one kept
    return codebook, tuple(names)


@dataclass(frozen=True, eq=False)
class AcousticModel:
    """The Gaussians, mixture weights and senone codebooks of a PTM acoustic model.

    Attributes
    ----------
    means, variances : ndarray
        (n_codebook, 3, n_density, 13); variances floored at :data:`VARIANCE_FLOOR`.
    log_weights : ndarray
        (3, n_density, n_senone): log mixture weight (nats) of every density in every senone.
    senone_codebook : ndarray of int
        (n_senone,): the codebook (base phone) of every senone.
    phones : tuple of str
        (n_codebook,): the base phone of every codebook (CMUdict's phones, ``SIL`` and the
        noises ``+NSN+``, ``+SPN+``).
    """

    means: np.ndarray
    variances: np.ndarray
    log_weights: np.ndarray
    senone_codebook: np.ndarray
    phones: tuple[str, ...]

    @classmethod
    @functools.cache
    def load(cls, directory: str | None = None) -> AcousticModel:
        """Read the model in ``directory`` (default: the wheel's, :func:`model_dir`); cached."""
        path = Path(directory) if directory is not None else model_dir()
        means = _s3_gaussians(path / "means")
        variances = np.maximum(_s3_gaussians(path / "variances"), VARIANCE_FLOOR)
        log_weights = _mixture_log_weights(path / "sendump", means.shape[2])
        codebook, phones = _read_mdef(path / "mdef")
        if codebook.size != log_weights.shape[2] or codebook.min() < 0:
            raise ValueError(f"{path}: the senones of mdef and sendump do not match")
        if len(phones) != means.shape[0]:
            raise ValueError(f"{path}: expected one codebook per base phone of mdef")
        return cls(means, variances, log_weights, codebook, phones)

    @functools.cached_property
    def extended_means(self) -> np.ndarray:
        """ξ = [μ, 1] of every Gaussian, (n_codebook · n_density, 3, 14), codebook-major."""
        mu = self.means.transpose(0, 2, 1, 3).reshape(-1, STREAMS, CEPSTRA)
        return np.concatenate([mu, np.ones((*mu.shape[:2], 1))], axis=-1)

    @functools.cached_property
    def extended_outer(self) -> np.ndarray:
        """ξ ξᵀ of every Gaussian, flattened, (n_codebook · n_density, 3, 196)."""
        xi = self.extended_means
        return (xi[..., :, None] * xi[..., None, :]).reshape(*xi.shape[:2], -1)

    def density_log_likelihoods(self, feats: np.ndarray, codebooks: np.ndarray) -> np.ndarray:
        """log N(o_t; μ, Σ) of every density of codebook ``codebooks[t]``, per stream (nats).

        ``feats`` (T, 3, 13), ``codebooks`` (T,) or (T, C) → (T, [C,] 3, n_density).
        """
        mu = self.means[codebooks]
        var = self.variances[codebooks]
        o = feats.reshape(feats.shape[:1] + (1,) * (mu.ndim - 4) + feats.shape[1:])
        diff = o[..., None, :] - mu
        return -0.5 * (np.log(2 * np.pi * var) + diff**2 / var).sum(-1)

    def senone_log_likelihoods(self, feats: np.ndarray, top_n: int | None = None) -> np.ndarray:
        """log p(o_t | senone) of every senone at every frame, (T, n_senone), nats.

        ``feats`` (T, 3, 13). ``top_n``: as PocketSphinx, only the ``top_n`` densities of each
        codebook and stream that score best on the frame enter the sum (its ``-topn``, 4 by
        default); None uses all of them. Every senone of every frame at once takes about
        16 MB per frame: meant for a few frames (the check against PocketSphinx's scores).
        """
        feats = np.asarray(feats, dtype=np.float64)
        if feats.ndim != 3 or feats.shape[1:] != (STREAMS, CEPSTRA):
            raise ValueError(f"feats: expected shape (T, {STREAMS}, {CEPSTRA}), got {feats.shape}")
        n_codebook = self.means.shape[0]
        dens = self.density_log_likelihoods(
            feats, np.broadcast_to(np.arange(n_codebook), (len(feats), n_codebook))
        )  # T, C, 3, K
        if top_n is not None:
            kth = np.sort(dens, axis=-1)[..., -top_n][..., None]
            dens = np.where(dens >= kth, dens, -np.inf)
        per_senone = dens[:, self.senone_codebook]  # T, S, 3, K
        weights = self.log_weights.transpose(2, 0, 1)[None]  # 1, S, 3, K
        return logsumexp(per_senone + weights, axis=-1).sum(-1)


# --------------------------------------------------------------------------------------------
# Features and alignments, read back from PocketSphinx
# --------------------------------------------------------------------------------------------


def features(cepstra: np.ndarray, cmn_mean: np.ndarray) -> np.ndarray:
    """The ``1s_c_d_dd`` features PocketSphinx computes from ``cepstra`` (T, 13).

    Its live cepstral-mean normalisation subtracts ``cmn_mean`` (13,) from every frame whose
    c0 is not negative (it leaves the others as they are); then, with the first and last
    frames repeated at the edges, d_t = c_{t+2} − c_{t−2} and dd_t = (c_{t+3} − c_{t−1}) −
    (c_{t+1} − c_{t−3}). Returns (T, 3, 13): cepstra, deltas, double deltas.
    """
    cep = np.asarray(cepstra, dtype=np.float64)
    mean = np.asarray(cmn_mean, dtype=np.float64)
    if cep.ndim != 2 or cep.shape[1] != CEPSTRA or len(cep) < 1:
        raise ValueError(f"cepstra: expected shape (T, {CEPSTRA}), got {cep.shape}")
    if mean.shape != (CEPSTRA,):
        raise ValueError(f"cmn_mean: expected shape ({CEPSTRA},), got {mean.shape}")
    c = np.where(cep[:, :1] >= 0, cep - mean, cep)
    p = np.concatenate([np.repeat(c[:1], 3, 0), c, np.repeat(c[-1:], 3, 0)])
    t = np.arange(len(c)) + 3
    d = p[t + 2] - p[t - 2]
    dd = (p[t + 3] - p[t - 1]) - (p[t + 1] - p[t - 3])
    return np.stack([c, d, dd], axis=1)


@dataclass(frozen=True, eq=False)
class Alignment:
    """An utterance as PocketSphinx's front end and forced alignment saw it.

    Attributes
    ----------
    features : ndarray
        (T, 3, 13), :func:`features` of the decoder's own cepstra and cepstral mean.
    senones : ndarray of int
        (T,): the senone every frame is aligned to (−1 for a frame the alignment left out).
    """

    features: np.ndarray
    senones: np.ndarray


def _read_mfc(path: Path) -> np.ndarray:
    """A Sphinx MFCC log file: big-endian int32 count, then float32 cepstra."""
    data = path.read_bytes()
    (count,) = struct.unpack_from(">i", data, 0)
    if count != (len(data) - 4) // 4 or count % CEPSTRA:
        raise ValueError(f"{path.name}: expected {CEPSTRA} cepstra per frame")
    return np.frombuffer(data, ">f4", count, 4).reshape(-1, CEPSTRA).astype(np.float64)


#: The temporary directories the aligners log their cepstra into, removed when the process
#: ends (``TemporaryDirectory``'s finaliser): kept here so that none is removed before.
_LOG_DIRS: list[tempfile.TemporaryDirectory] = []


@functools.cache
def _aligner(warp: float):
    """One aligning decoder per process and warp factor, logging its cepstra into a temporary
    directory of its own, removed when the process ends."""
    import pocketsphinx

    from nao_fusion.speech import recognition

    _LOG_DIRS.append(tempfile.TemporaryDirectory(prefix="nao-fusion-mfc-"))
    log_dir = _LOG_DIRS[-1].name
    kwargs = {"lm": None, "loglevel": "FATAL", "mfclogdir": log_dir}
    if warp != 1.0:
        kwargs.update(warp_type="inverse_linear", warp_params=repr(float(warp)))
    decoder = pocketsphinx.Decoder(**kwargs)
    for word, phones in recognition.EXTRA_PRONUNCIATIONS.items():
        decoder.add_word(word, phones)
    return decoder, Path(log_dir)


def align(pcm: bytes, text: str, *, warp: float = 1.0) -> Alignment:
    """Force-align ``text`` to ``pcm`` (16 kHz int16 bytes) and read back what PocketSphinx saw.

    The decoder is primed on the utterance first, as the recogniser's passes are
    (:func:`nao_fusion.speech.recognition._prime`), so the cepstral mean read is the one the
    recogniser subtracts. The text is aligned between two optional silences (without them,
    PocketSphinx 5.1's state alignment fails on some utterances).

    Parameters
    ----------
    pcm : bytes
        What the recogniser hears (:meth:`~nao_fusion.speech.recognition.Recogniser.decoder_audio`).
    text : str
        Whitespace-separated words of the decoder's dictionary.
    warp : float
        Front-end frequency warp (1.0: none), as :attr:`Recogniser.warps`.

    Raises
    ------
    ValueError
        A word of ``text`` is not in the dictionary, or the text cannot be aligned.
    """
    from nao_fusion.speech import recognition

    decoder, log_dir = _aligner(float(warp))
    words = str(text).split()
    unknown = [w for w in words if decoder.lookup_word(w) is None]
    if not words or unknown:
        raise ValueError(f"text: expected words of the dictionary, got {text!r} ({unknown})")
    recognition._prime(decoder, pcm)
    mean = np.array([float(v) for v in decoder.get_cmn().split(",")])
    try:
        decoder.set_align_text(" ".join(["<sil>", *words, "<sil>"]))
        decoder.start_utt()
        decoder.process_raw(pcm, full_utt=True)
        decoder.end_utt()
        decoder.set_alignment()
        for old in log_dir.glob("*.mfc"):
            old.unlink()
        decoder.start_utt()
        decoder.process_raw(pcm, full_utt=True)
        decoder.end_utt()
        states = list(decoder.get_alignment().states())
    except RuntimeError as error:
        raise ValueError(f"text: could not align {text!r} to the utterance ({error})") from None
    (logged,) = log_dir.glob("*.mfc")
    cepstra = _read_mfc(logged)
    logged.unlink()
    senones = np.full(len(cepstra), -1)
    for state in states:
        senones[state.start : state.start + state.duration] = int(state.name)
    return Alignment(features(cepstra, mean), senones)


# --------------------------------------------------------------------------------------------
# MLLR
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class MllrTransform:
    """A global MLLR transform of the means, one affine map per stream: μ' = A μ + b.

    Attributes
    ----------
    A : ndarray
        (3, 13, 13).
    b : ndarray
        (3, 13).
    """

    A: np.ndarray
    b: np.ndarray

    @classmethod
    def identity(cls) -> MllrTransform:
        """The transform that leaves the model as it is."""
        return cls(
            np.broadcast_to(np.eye(CEPSTRA), (STREAMS, CEPSTRA, CEPSTRA)).copy(),
            np.zeros((STREAMS, CEPSTRA)),
        )

    @classmethod
    def parse(cls, text: str) -> MllrTransform:
        """The transform of a ``-mllr`` file's ``text`` (:meth:`text`'s format: one class,
        3 streams of 13; the variance scales must be 1, as this module writes them).

        Raises
        ------
        ValueError
            Not such a file.
        """
        try:
            values = [float(v) for v in text.split()]
        except ValueError:
            raise ValueError("text: expected numbers only") from None
        per_stream = 1 + CEPSTRA * CEPSTRA + 2 * CEPSTRA
        if len(values) != 2 + STREAMS * per_stream or values[:2] != [1.0, float(STREAMS)]:
            raise ValueError(f"text: expected one class and {STREAMS} streams of {CEPSTRA}")
        streams = np.array(values[2:]).reshape(STREAMS, per_stream)
        if not np.all(streams[:, 0] == CEPSTRA) or not np.all(streams[:, -CEPSTRA:] == 1.0):
            raise ValueError(f"text: expected streams of {CEPSTRA} with variance scales 1")
        a = streams[:, 1 : 1 + CEPSTRA * CEPSTRA].reshape(STREAMS, CEPSTRA, CEPSTRA)
        return cls(a, streams[:, 1 + CEPSTRA * CEPSTRA : 1 + CEPSTRA * CEPSTRA + CEPSTRA])

    def text(self) -> str:
        """The transform in PocketSphinx's ``-mllr`` file format (one class, variances kept)."""
        fmt = functools.partial(np.format_float_positional, unique=True, trim="-")
        lines = ["1", str(STREAMS)]
        for a, b in zip(self.A, self.b, strict=True):
            lines.append(str(CEPSTRA))
            lines += [" ".join(fmt(v) for v in row) for row in a]
            lines.append(" ".join(fmt(v) for v in b))
            lines.append(" ".join(["1"] * CEPSTRA))
        return "\n".join(lines) + "\n"

    def write(self, path: str | os.PathLike) -> Path:
        """Write :meth:`text` to ``path`` (whole or not at all) and return the path."""
        path = Path(path)
        partial = path.with_name(path.name + ".partial")
        partial.write_text(self.text())
        partial.replace(path)
        return path

    def apply(self, means: np.ndarray) -> np.ndarray:
        """The transformed ``means`` (..., 3, n_density, 13), as PocketSphinx applies it."""
        return np.einsum("fij,...fkj->...fki", self.A, means) + self.b[:, None, :]


@dataclass(frozen=True, eq=False)
class MllrStatistics:
    """Sufficient statistics of an MLLR estimate, additive over utterances.

    Attributes
    ----------
    occupancy : ndarray
        (n_codebook, 3, n_density): Σ_t γ_t(density), the frames' posterior mass on every
        Gaussian given their aligned senone.
    first_order : ndarray
        (n_codebook, 3, n_density, 13): Σ_t γ_t(density) o_t.
    frames : int
        Aligned frames accumulated.
    second_order : ndarray or None
        (n_codebook, 3, n_density, 13): Σ_t γ_t(density) o_t², element-wise, for a variance
        transform (:meth:`variance_scales`); None where not accumulated (the mean transform
        does not need it).
    """

    occupancy: np.ndarray
    first_order: np.ndarray
    frames: int
    second_order: np.ndarray | None = None

    @classmethod
    def zeros(cls, model: AcousticModel, *, second_order: bool = False) -> MllrStatistics:
        """No data (``second_order``: with a zero :attr:`second_order`)."""
        shape = model.means.shape
        return cls(
            np.zeros(shape[:3]), np.zeros(shape), 0, np.zeros(shape) if second_order else None
        )

    @classmethod
    def of_alignment(
        cls, alignment: Alignment, model: AcousticModel, *, second_order: bool = False
    ) -> MllrStatistics:
        """The E step on one aligned utterance: every frame's posterior over the densities of
        its senone's codebook, γ_t(k) ∝ w_{s,k} N(o_t; μ_k, Σ_k), per stream
        (``second_order``: :attr:`second_order` too)."""
        keep = alignment.senones >= 0
        feats, senones = alignment.features[keep], alignment.senones[keep]
        codebooks = model.senone_codebook[senones]
        log_post = model.density_log_likelihoods(feats, codebooks)  # T, 3, K
        log_post = log_post + model.log_weights[:, :, senones].transpose(2, 0, 1)
        gamma = np.exp(log_post - logsumexp(log_post, axis=-1, keepdims=True))
        n, (n_codebook, _, n_density, _) = len(senones), model.means.shape
        one_hot = np.zeros((n, n_codebook))
        one_hot[np.arange(n), codebooks] = 1.0
        # sums over the frames of each codebook, as matrix products
        occupancy = (one_hot.T @ gamma.reshape(n, -1)).reshape(n_codebook, STREAMS, n_density)
        weighted = gamma[..., None] * feats[:, :, None, :]
        first = (one_hot.T @ weighted.reshape(n, -1)).reshape(model.means.shape)
        second = None
        if second_order:
            squared = (weighted * feats[:, :, None, :]).reshape(n, -1)
            second = (one_hot.T @ squared).reshape(model.means.shape)
        return cls(occupancy, first, int(keep.sum()), second)

    def _second_with(self, other: MllrStatistics, sign: float) -> np.ndarray | None:
        if (self.second_order is None) != (other.second_order is None):
            raise ValueError("statistics: one has second-order sums and the other has not")
        if self.second_order is None:
            return None
        return self.second_order + sign * other.second_order

    def __add__(self, other: MllrStatistics) -> MllrStatistics:
        return MllrStatistics(
            self.occupancy + other.occupancy,
            self.first_order + other.first_order,
            self.frames + other.frames,
            self._second_with(other, 1.0),
        )

    def __sub__(self, other: MllrStatistics) -> MllrStatistics:
        return MllrStatistics(
            self.occupancy - other.occupancy,
            self.first_order - other.first_order,
            self.frames - other.frames,
            self._second_with(other, -1.0),
        )

    def transform(self, model: AcousticModel) -> MllrTransform:
        """The M step: per stream f and dimension i, the row w = [A_i, b_i] solving G w = k,
        G = Σ_k γ_k / σ²_ki ξ_k ξ_kᵀ, k = Σ_k (Σ_t γ_tk o_ti) / σ²_ki ξ_k, ξ_k = [μ_k, 1]
        (Leggetter & Woodland 1995, diagonal covariances).

        Raises
        ------
        ValueError
            Too little data for the 3 × 13 × 14 parameters (a singular system).
        """
        xi, outer = model.extended_means, model.extended_outer  # (N, 3, 14), (N, 3, 196)
        inv_var = (1.0 / model.variances).transpose(0, 2, 1, 3).reshape(-1, STREAMS, CEPSTRA)
        occ = self.occupancy.transpose(0, 2, 1).reshape(-1, STREAMS)
        first = self.first_order.transpose(0, 2, 1, 3).reshape(-1, STREAMS, CEPSTRA)
        size = CEPSTRA + 1
        # per stream, sums over the N Gaussians as matrix products
        g = np.stack(
            [((occ[:, f, None] * inv_var[:, f]).T @ outer[:, f]) for f in range(STREAMS)]
        ).reshape(STREAMS, CEPSTRA, size, size)
        k = np.stack([(first[:, f] * inv_var[:, f]).T @ xi[:, f] for f in range(STREAMS)])
        try:
            w = np.linalg.solve(g, k[..., None])[..., 0]  # 3, 13, 14
        except np.linalg.LinAlgError:
            raise ValueError(
                f"statistics: too little adaptation data for a transform ({self.frames} frames)"
            ) from None
        if not np.all(np.isfinite(w)):
            raise ValueError(f"statistics: the transform is not finite ({self.frames} frames)")
        return MllrTransform(w[..., :CEPSTRA], w[..., CEPSTRA])

    def variance_scales(self, model: AcousticModel, transform: MllrTransform) -> np.ndarray:
        """One global diagonal variance transform after the mean transform: every variance
        of stream f and dimension d scaled by

        h_fd = Σ_k Σ_t γ_tk (o_tfd − μ'_kfd)² / σ²_kfd  /  Σ_k Σ_t γ_tk,

        μ' the means moved by ``transform``: the maximum-likelihood scale of a transform
        σ'² = h σ² shared by every Gaussian (M. J. F. Gales, P. C. Woodland, "Mean and
        variance adaptation within the MLLR framework", Computer Speech and Language 10(4),
        1996, with H diagonal). Returns (3, 13).

        Raises
        ------
        ValueError
            No :attr:`second_order` (accumulate with ``second_order=True``), or no data.
        """
        if self.second_order is None:
            raise ValueError("statistics: no second-order sums (of_alignment(second_order=True))")
        moved = transform.apply(model.means)  # n_codebook, 3, K, 13
        occ = self.occupancy[..., None]
        squares = self.second_order - 2 * moved * self.first_order + moved**2 * occ
        weight = occ[..., 0].sum(axis=(0, 2))  # per stream
        if not np.all(weight > 0):
            raise ValueError(f"statistics: no aligned frames ({self.frames} frames)")
        h = (squares / model.variances).sum(axis=(0, 2)) / weight[:, None]
        return np.maximum(h, 1e-3)  # a rounding below 0 never gives a zero variance

    def map_means(self, prior_means: np.ndarray, tau: float) -> np.ndarray:
        """Maximum a posteriori means, μ̂ = (τ μ₀ + Σ_t γ_t o_t) / (τ + Σ_t γ_t), per Gaussian
        (Gauvain & Lee, "Maximum a posteriori estimation for multivariate Gaussian mixture
        observations of Markov chains", IEEE Trans. Speech Audio Process. 2(2), 1994).

        A Gaussian the data did not reach keeps its prior mean; one it reached often moves
        to the mean of its frames. The occupancies are those of this E step.

        Parameters
        ----------
        prior_means : ndarray
            (n_codebook, 3, n_density, 13), such as the model's means moved by a transform
            (:meth:`MllrTransform.apply`).
        tau : float
            Weight of the prior, in frames (> 0).
        """
        prior = np.asarray(prior_means, dtype=np.float64)
        if prior.shape != self.first_order.shape:
            raise ValueError(
                f"prior_means: expected shape {self.first_order.shape}, got {prior.shape}"
            )
        if not (is_real_number(tau) and np.isfinite(tau) and tau > 0):
            raise ValueError(f"tau: expected a prior weight > 0 (frames), got {tau!r}")
        occupancy = self.occupancy[..., None]
        return (tau * prior + self.first_order) / (tau + occupancy)

    def restricted(self, codebooks: np.ndarray) -> MllrStatistics:
        """These statistics with every codebook outside the boolean mask ``codebooks``
        (n_codebook,) emptied: the data of one regression class (:func:`class_means`)."""
        mask = np.asarray(codebooks)
        if mask.dtype != bool or mask.shape != self.occupancy.shape[:1]:
            raise ValueError(
                f"codebooks: expected a boolean mask of shape {self.occupancy.shape[:1]}, "
                f"got {mask.dtype} {mask.shape}"
            )
        occupancy = np.where(mask[:, None, None], self.occupancy, 0.0)
        first = np.where(mask[:, None, None, None], self.first_order, 0.0)
        second = None
        if self.second_order is not None:
            second = np.where(mask[:, None, None, None], self.second_order, 0.0)
        return MllrStatistics(occupancy, first, int(np.rint(occupancy[:, 0].sum())), second)


#: Broad phonetic classes of the model's base phones, for :func:`class_means`: CMUdict's
#: vowels, silence with the noises, and the consonants (every other phone). Our choice: the
#: first split of the usual regression-class trees (M. J. F. Gales, "The generation and use of
#: regression class trees for MLLR adaptation", Cambridge University tech. report
#: CUED/F-INFENG/TR263, 1996).
BROAD_CLASSES: dict[str, frozenset[str]] = {
    "silence and noise": frozenset({"SIL", "+NSN+", "+SPN+"}),
    "vowels": frozenset(
        "AA AE AH AO AW AY EH ER EY IH IY OW OY UH UW".split()  # CMUdict's 15 vowels
    ),
}

#: Aligned frames a broad class needs for a transform of its own (:func:`class_means`); below
#: it, the class keeps the global transform. Our choice: about 50 frames per parameter row.
CLASS_MIN_FRAMES = 700.0


def broad_classes(model: AcousticModel) -> np.ndarray:
    """The class of every codebook of ``model``, (n_codebook,) int: the index in
    :data:`BROAD_CLASSES` of its base phone's class, or ``len(BROAD_CLASSES)`` (the
    consonants)."""
    names = list(BROAD_CLASSES.values())
    return np.array(
        [
            next((i for i, members in enumerate(names) if p in members), len(names))
            for p in model.phones
        ]
    )


def class_means(
    statistics: MllrStatistics,
    model: AcousticModel,
    classes: np.ndarray | None = None,
    min_frames: float = CLASS_MIN_FRAMES,
) -> np.ndarray:
    """The model's means moved by one MLLR transform per regression class.

    Every class (a value of ``classes``, one per codebook) with at least ``min_frames``
    aligned frames gets the transform of its own statistics
    (:meth:`MllrStatistics.restricted`); every other codebook the global transform of all of
    them (:meth:`MllrStatistics.transform`). With one class this is the global transform.

    Parameters
    ----------
    statistics : MllrStatistics
    model : AcousticModel
    classes : ndarray of int, optional
        (n_codebook,): the class of every codebook; default :func:`broad_classes`.
    min_frames : float
        Frames a class needs for a transform of its own.

    Returns
    -------
    ndarray
        (n_codebook, 3, n_density, 13).

    Raises
    ------
    ValueError
        Too little data for the global transform, or ``classes`` of the wrong shape.
    """
    classes = broad_classes(model) if classes is None else np.asarray(classes)
    if classes.shape != model.means.shape[:1] or not np.issubdtype(classes.dtype, np.integer):
        raise ValueError(
            f"classes: expected one integer class per codebook, shape {model.means.shape[:1]}, "
            f"got {classes.dtype} {classes.shape}"
        )
    moved = statistics.transform(model).apply(model.means)
    for value in np.unique(classes):
        mask = classes == value
        part = statistics.restricted(mask)
        if part.frames < min_frames:
            continue
        try:
            moved[mask] = part.transform(model).apply(model.means[mask])
        except ValueError:  # a class whose data leave its system singular keeps the global
            continue
    return moved


#: The files of a model directory in the wheel's format, every one of which PocketSphinx reads.
MODEL_FILES = (
    "feat.params",
    "mdef",
    "means",
    "noisedict",
    "sendump",
    "transition_matrices",
    "variances",
)


def write_model(
    means: np.ndarray, directory: str | os.PathLike, *, variances: np.ndarray | None = None
) -> Path:
    """A copy of the wheel's acoustic model (:func:`model_dir`) whose means are ``means``
    (and variances ``variances``, if given).

    For means no single MLLR transform gives (:func:`class_means`,
    :meth:`MllrStatistics.map_means`), decoded with ``Recogniser(model=directory)``. The
    other files are linked to the wheel's (copied where links cannot be made). Whole or not
    at all: the copy is written beside ``directory`` and renamed into place.

    Parameters
    ----------
    means : ndarray
        (n_codebook, 3, n_density, 13), the shape of the wheel's.
    directory : path
        Where the model goes; must not exist yet.
    variances : ndarray, optional
        The same shape, every value > 0 (e.g. scaled by :meth:`MllrStatistics.variance_scales`);
        default: the wheel's variances (linked).

    Returns
    -------
    Path
        ``directory``.
    """
    import shutil

    source = model_dir()
    expected = AcousticModel.load().means.shape
    if np.shape(means) != expected:
        raise ValueError(f"means: expected the wheel's shape {expected}, got {np.shape(means)}")
    written = {"means": _s3_gaussians_bytes(means)}
    if variances is not None:
        v = np.asarray(variances, dtype=np.float64)
        if v.shape != expected or not np.all(np.isfinite(v) & (v > 0)):
            raise ValueError(
                f"variances: expected positive finite values of the wheel's shape {expected}, "
                f"got shape {v.shape}"
            )
        written["variances"] = _s3_gaussians_bytes(v)
    target = Path(directory)
    if target.exists():
        raise FileExistsError(f"directory: expected a path that does not exist yet, got {target}")
    partial = target.with_name(target.name + ".partial")
    shutil.rmtree(partial, ignore_errors=True)
    partial.mkdir(parents=True)
    try:
        for name in MODEL_FILES:
            if name in written:
                (partial / name).write_bytes(written[name])
                continue
            try:
                (partial / name).symlink_to(source / name)
            except OSError:
                shutil.copyfile(source / name, partial / name)
        partial.rename(target)
    except BaseException:
        shutil.rmtree(partial, ignore_errors=True)
        raise
    return target


def model_digest(directory: str | os.PathLike) -> tuple[str, str]:
    """``(resolved path, SHA-256 of its files' names and contents)`` of a model directory in
    the wheel's format (:data:`MODEL_FILES`): what tells one model's decoder from another's.

    Raises
    ------
    ValueError
        Not a directory holding every file of :data:`MODEL_FILES`.
    """
    import hashlib

    path = Path(directory)
    missing = [name for name in MODEL_FILES if not (path / name).is_file()]
    if not path.is_dir() or missing:
        raise ValueError(
            f"model: expected a directory with the acoustic model files {MODEL_FILES}, got "
            f"{str(directory)!r} (missing: {', '.join(missing)})"
        )
    digest = hashlib.sha256()
    for name in MODEL_FILES:
        digest.update(name.encode() + b"\0" + (path / name).read_bytes())
    return str(path.resolve()), digest.hexdigest()
