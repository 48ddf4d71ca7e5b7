"""Speech synthesis with espeak-ng: the person's command and the robot's spoken answer.

Thesis Appendix B (title only): NAO answers through its speaker (§2.1.2, "answers").
Thesis: the synthesiser is not available; our choice: the ``espeak-ng`` program (Debian
package ``espeak-ng``, installed by ``make system-deps``), run as a separate process, so
that no GPL code is linked into the package. It speaks both sides of the dialogue: the
commands the recogniser is measured on (several voices and speeds, standing in for several
people) and the robot's answer. espeak-ng is deterministic: the same text, voice and speed
give the same samples.
"""

from __future__ import annotations

import io
import shutil
import subprocess
import wave

import numpy as np

from nao_fusion.core.scalars import is_whole_number

__all__ = [
    "ESPEAK",
    "SynthesisUnavailableError",
    "espeak_available",
    "synthesise",
]

#: The synthesiser's executable.
ESPEAK = "espeak-ng"


class SynthesisUnavailableError(RuntimeError):
    """espeak-ng is not installed (the message says how to install it)."""


def espeak_available() -> bool:
    """True when the ``espeak-ng`` executable is on ``PATH``."""
    return shutil.which(ESPEAK) is not None


def synthesise(
    text: str, voice: str = "en-us", speed_wpm: int = 175, pitch: int = 50
) -> tuple[int, np.ndarray]:
    """Speak ``text`` with espeak-ng and return the audio.

    Parameters
    ----------
    text : str
        What to say (plain text, no SSML).
    voice : str
        An espeak-ng voice, optionally with a variant (``"en-us"``, ``"en-gb"``,
        ``"en-us+f3"``: American English, British English, a female American variant).
    speed_wpm : int
        Speaking rate, words per minute (espeak-ng ``-s``, 80–450; its default is 175).
    pitch : int
        Pitch adjustment 0–99 (espeak-ng ``-p``; default 50).

    Returns
    -------
    rate : int
        Sample rate (Hz; 22 050 for espeak-ng's voices).
    samples : ndarray (N,) float64
        Mono samples in [−1, 1].

    Raises
    ------
    SynthesisUnavailableError
        espeak-ng is not installed.
    ValueError
        Empty text, an unknown voice, or a speed or pitch out of range.
    """
    if not isinstance(text, str) or not text.strip():
        raise ValueError(f"text: expected a non-empty string, got {text!r}")
    if not is_whole_number(speed_wpm) or not 80 <= speed_wpm <= 450:
        raise ValueError(f"speed_wpm: expected words per minute in [80, 450], got {speed_wpm!r}")
    if not is_whole_number(pitch) or not 0 <= pitch <= 99:
        raise ValueError(f"pitch: expected an integer in [0, 99], got {pitch!r}")
    exe = shutil.which(ESPEAK)
    if exe is None:
        raise SynthesisUnavailableError(
            "espeak-ng is not installed: install the Debian package espeak-ng "
            "(apt-get install espeak-ng; `make system-deps` does it when run as root)"
        )
    cmd = [exe, "-v", voice, "-s", str(int(speed_wpm)), "-p", str(int(pitch)), "--stdout", text]
    result = subprocess.run(cmd, capture_output=True, check=False)
    if result.returncode != 0 or len(result.stdout) <= 44:
        message = result.stderr.decode("utf-8", errors="replace").strip()
        raise ValueError(f"voice: espeak-ng could not speak with voice {voice!r} ({message})")
    with wave.open(io.BytesIO(result.stdout)) as audio:
        rate = audio.getframerate()
        width = audio.getsampwidth()
        pcm = audio.readframes(audio.getnframes())
    if width != 2:  # pragma: no cover - espeak-ng always writes 16-bit PCM
        raise ValueError(f"espeak-ng wrote {8 * width}-bit audio; expected 16-bit PCM")
    samples = np.frombuffer(pcm, dtype="<i2").astype(np.float64) / 32768.0
    return int(rate), samples
