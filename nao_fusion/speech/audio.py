"""Audio files for the spoken command and the spoken answer: WAV in and out, resampling.

Thesis Appendix B.1 (title only): NAO hears the command through its microphones. Here all
audio is files (no audio hardware): a command is a WAV file at *any* sample rate, read by
:func:`read_wav` and brought to the 16 kHz the recogniser's acoustic model was trained at by
:func:`resample_to` — a polyphase FIR resampler (:func:`scipy.signal.resample_poly`) whose
low-pass filter (a Kaiser-windowed sinc, β = 5) removes the band above the new Nyquist
frequency *before* decimation, so that nothing aliases into the speech band.

Samples inside the package are float64 in [−1, 1] (mono); 16-bit integer PCM only at the
file boundary and at the recogniser's input.
"""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np

from nao_fusion.core.scalars import is_real_number, is_whole_number

__all__ = [
    "MIN_RATE_HZ",
    "WavError",
    "noise_floor",
    "read_wav",
    "resample_to",
    "to_int16",
    "write_wav",
]

#: Lowest sample rate accepted (Hz): telephone speech. Below it the consonants are gone.
MIN_RATE_HZ = 8000

#: Shortest command accepted (s): shorter is a click, not a command.
MIN_DURATION_S = 0.2


class WavError(ValueError):
    """A WAV file (or sample array) that cannot be a spoken command; the message says why."""


def read_wav(path) -> tuple[int, np.ndarray]:
    """Read a PCM or float WAV file as mono float samples.

    Parameters
    ----------
    path : str or Path
        A RIFF/WAVE file: integer PCM (8, 16, 24 or 32 bit) or IEEE float, any sample rate
        ≥ :data:`MIN_RATE_HZ`, any number of channels (averaged to mono).

    Returns
    -------
    rate : int
        Sample rate (Hz).
    samples : ndarray (N,) float64
        Mono samples in [−1, 1].

    Raises
    ------
    WavError
        The file is missing, not a WAV file, empty, shorter than 0.2 s, or its rate is below
        8 kHz; the message names the file as given and the problem.
    """
    from scipy.io import wavfile

    path = Path(path)
    if not path.is_file():
        raise WavError(f"wav: no file {str(path)!r} (expected a WAV file of a spoken command)")
    try:
        rate, data = wavfile.read(path)
    except (ValueError, OSError, EOFError) as error:
        raise WavError(f"wav: {str(path)!r} is not a readable WAV file ({error})") from None
    return int(rate), _as_mono_float(data, rate, str(path))


def _as_mono_float(data: np.ndarray, rate: int, name: str) -> np.ndarray:
    if rate < MIN_RATE_HZ:
        raise WavError(f"wav: {name!r} has a sample rate of {rate} Hz; expected ≥ {MIN_RATE_HZ} Hz")
    x = np.asarray(data)
    if x.dtype == np.uint8:  # 8-bit WAV is unsigned
        x = (x.astype(np.float64) - 128.0) / 128.0
    elif np.issubdtype(x.dtype, np.integer):
        x = x.astype(np.float64) / float(-np.iinfo(x.dtype).min)
    elif np.issubdtype(x.dtype, np.floating):
        x = x.astype(np.float64)
    else:
        raise WavError(f"wav: {name!r} has samples of type {x.dtype}; expected PCM or float")
    if x.ndim == 2:
        x = x.mean(axis=1)
    if x.ndim != 1 or x.size < MIN_DURATION_S * rate:
        raise WavError(
            f"wav: {name!r} holds {x.size / rate:.3f} s of audio; expected at least "
            f"{MIN_DURATION_S} s"
        )
    if not np.all(np.isfinite(x)):
        raise WavError(f"wav: {name!r} has non-finite samples")
    return np.clip(x, -1.0, 1.0)


def resample_to(samples, rate: int, target: int = 16000) -> np.ndarray:
    """Resample mono samples from ``rate`` to ``target`` Hz with an anti-alias filter.

    :func:`scipy.signal.resample_poly` with up/down factors ``target/g``, ``rate/g``
    (g = gcd): upsample by zero-stuffing, low-pass at min(rate, target)/2 with a
    Kaiser-windowed FIR filter (β = 5), downsample. 22 050 Hz → 16 000 Hz is up 320, down 441.

    Parameters
    ----------
    samples : array_like (N,)
        Mono float samples.
    rate, target : int
        Sample rates (Hz), each ≥ 8 kHz.

    Returns
    -------
    ndarray (M,) float64
        M = ceil(N·target/rate). Unchanged (a copy) when ``rate == target``.
    """
    from scipy.signal import resample_poly

    x = np.asarray(samples, dtype=np.float64)
    if x.ndim != 1:
        raise WavError(f"samples: expected a mono (N,) array, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise WavError("samples: expected finite values, got NaN or infinity")
    for name, value in (("rate", rate), ("target", target)):
        if not is_whole_number(value) or value < MIN_RATE_HZ:
            raise WavError(
                f"{name}: expected an integer sample rate ≥ {MIN_RATE_HZ} Hz, got {value!r}"
            )
    if rate == target:
        return x.copy()
    g = math.gcd(int(rate), int(target))
    return resample_poly(x, int(target) // g, int(rate) // g)


def noise_floor(n: int, level_dbfs: float, seed: int) -> np.ndarray:
    """Seeded white Gaussian noise of RMS ``level_dbfs`` (dB re full scale), shape (n,)."""
    if not is_whole_number(n) or n < 0:
        raise ValueError(f"n: expected a number of samples ≥ 0, got {n!r}")
    if not (is_real_number(level_dbfs) and math.isfinite(level_dbfs)):
        raise ValueError(f"level_dbfs: expected a finite level in dB, got {level_dbfs!r}")
    rng = np.random.default_rng(seed)
    return rng.standard_normal(n) * 10.0 ** (level_dbfs / 20.0)


def to_int16(samples) -> np.ndarray:
    """Float samples in [−1, 1] → 16-bit PCM (rounded, clipped)."""
    x = np.asarray(samples, dtype=np.float64)
    if not np.all(np.isfinite(x)):  # NaN would become 0, silence, with only a warning
        raise WavError("samples: expected finite values, got NaN or infinity")
    return np.clip(np.round(x * 32767.0), -32768, 32767).astype(np.int16)


def write_wav(path, rate: int, samples) -> Path:
    """Write mono float samples as a 16-bit PCM WAV file (deterministic bytes) and return it."""
    import wave

    path = Path(path)
    pcm = to_int16(samples)
    buffer = io.BytesIO()
    with wave.open(buffer, "wb") as out:
        out.setnchannels(1)
        out.setsampwidth(2)
        out.setframerate(int(rate))
        out.writeframes(pcm.astype("<i2").tobytes())
    path.write_bytes(buffer.getvalue())
    return path
