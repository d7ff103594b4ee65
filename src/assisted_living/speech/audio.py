"""Audio as the recogniser wants it: 16 kHz mono signed 16-bit little-endian PCM bytes.

WAV reading converts what it can (stereo to mono, other rates by polyphase resampling) and
refuses what it cannot (compressed or 8/24/32-bit files) with a clear error. Writing is
atomic (temporary file, fsync, rename), so a reader never sees half a WAV.
"""
import io
import math
import os
import wave
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from ..sequence_io import atomic_write_bytes

SAMPLE_RATE = 16000
SAMPLE_WIDTH = 2  # bytes, int16


def to_int16(pcm) -> np.ndarray:
    """int16 samples of little-endian PCM bytes (an odd trailing byte is an error)."""
    if len(pcm) % SAMPLE_WIDTH:
        raise ValueError(f"PCM of {len(pcm)} bytes is not whole int16 samples")
    return np.frombuffer(bytes(pcm), dtype="<i2")


def resample(samples: np.ndarray, rate_in: int, rate_out: int) -> np.ndarray:
    """int16 ``samples`` at ``rate_in`` Hz resampled to ``rate_out`` Hz (polyphase filter)."""
    if rate_in == rate_out:
        return np.asarray(samples, dtype=np.int16)
    from scipy.signal import resample_poly
    ratio = Fraction(rate_out, rate_in).limit_denominator(1000)
    y = resample_poly(np.asarray(samples, dtype=np.float64), ratio.numerator, ratio.denominator)
    return np.clip(np.round(y), -32768, 32767).astype(np.int16)


def read_wav(path, sample_rate: int = SAMPLE_RATE) -> bytes:
    """The PCM bytes of a 16-bit PCM WAV file, as mono at ``sample_rate`` Hz."""
    try:
        with wave.open(os.fspath(path), "rb") as w:
            channels, width, rate, n = w.getnchannels(), w.getsampwidth(), w.getframerate(), w.getnframes()
            frames = w.readframes(n)
    except (OSError, EOFError, wave.Error) as e:
        raise ValueError(f"cannot read WAV {path}: {e}") from None
    if width != SAMPLE_WIDTH:
        raise ValueError(f"WAV {path}: {8 * width}-bit samples, only 16-bit PCM is supported")
    x = np.frombuffer(frames[: len(frames) - len(frames) % (width * channels)], dtype="<i2")
    if channels > 1:
        x = np.round(x.reshape(-1, channels).astype(np.float64).mean(axis=1)).astype(np.int16)
    return resample(x, rate, sample_rate).astype("<i2").tobytes()


def write_wav(path, pcm, sample_rate: int = SAMPLE_RATE) -> None:
    """Write mono int16 PCM bytes to ``path`` atomically."""
    buffer = io.BytesIO()
    with wave.open(buffer, "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(SAMPLE_WIDTH)
        w.setframerate(sample_rate)
        w.writeframes(bytes(pcm))
    atomic_write_bytes(path, buffer.getvalue())


@dataclass(frozen=True)
class AudioStats:
    """What a WAV holds: ``duration`` s, ``rms`` and ``peak`` in int16 units, and
    ``active_duration``: the time (s) in 30 ms frames louder than ``-40 dBFS``."""
    duration: float
    rms: float
    peak: int
    active_duration: float

    @property
    def rms_dbfs(self) -> float:
        return 20 * math.log10(max(self.rms, 1e-9) / 32768)


def audio_stats(pcm, sample_rate: int = SAMPLE_RATE, active_dbfs: float = -40.0) -> AudioStats:
    x = to_int16(pcm).astype(np.float64)
    if x.size == 0:
        return AudioStats(0.0, 0.0, 0, 0.0)
    frame = max(1, int(0.03 * sample_rate))
    n = x.size // frame
    frames = x[: n * frame].reshape(n, frame) if n else x.reshape(1, -1)
    frame_rms = np.sqrt(np.mean(frames ** 2, axis=1))
    active = np.count_nonzero(frame_rms > 32768 * 10 ** (active_dbfs / 20)) * frames.shape[1]
    return AudioStats(duration=x.size / sample_rate, rms=float(np.sqrt(np.mean(x ** 2))),
                      peak=int(np.max(np.abs(x))), active_duration=active / sample_rate)


def wav_stats(path) -> AudioStats:
    """``audio_stats`` of a WAV file at its own sample rate (mono mixdown)."""
    with wave.open(os.fspath(path), "rb") as w:
        rate = w.getframerate()
    return audio_stats(read_wav(path, sample_rate=rate), sample_rate=rate)


def pad_and_noise(pcm, sample_rate: int = SAMPLE_RATE, pad: float = 0.3,
                  noise_rms: float = 10.0, seed: int = 0) -> bytes:
    """``pad`` s of silence on both sides plus a seeded Gaussian noise floor of ``noise_rms``
    (int16 units; 10 is about -70 dBFS, a quiet room through a decent microphone). Synthetic
    speech is otherwise surrounded by digital zeros, which no microphone produces and on
    which the recogniser's features are ill-defined."""
    x = to_int16(pcm).astype(np.float64)
    zeros = np.zeros(int(round(pad * sample_rate)))
    x = np.concatenate([zeros, x, zeros])
    if noise_rms > 0:
        x = x + np.random.default_rng(seed).normal(0.0, noise_rms, x.size)
    return np.clip(np.round(x), -32768, 32767).astype("<i2").tobytes()
