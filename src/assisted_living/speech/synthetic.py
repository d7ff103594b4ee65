"""Synthetic test speech: espeak-ng utterances as a microphone would give them.

espeak-ng output is resampled to 16 kHz mono, given ``pad`` s of silence on both sides and
a seeded Gaussian noise floor (``audio.pad_and_noise``), so every call with the same
arguments gives the same samples. Used by the tests, by the rostests of the speech and
reaction nodes, and by ``assisted-living speech-rates``. Audio is made at test time, never
committed.
"""
import hashlib

from .audio import SAMPLE_RATE, pad_and_noise, write_wav
from .tts import espeak_pcm

#: espeak-ng voices and speeds (words per minute) of the recognition-rate table: the US and
#: British voices, a female and a Klatt variant, each slow and at espeak's default speed.
RATE_VOICES = ("en-us", "en-us+f3", "en-us+klatt", "en")
RATE_SPEEDS = (130, 175)


def synthesize_utterance(text: str, voice: str = "en-us", speed: int = 150, pad: float = 0.3,
                         noise_rms: float = 10.0, seed=None, sample_rate: int = SAMPLE_RATE) -> bytes:
    """PCM bytes of ``text`` spoken by espeak-ng; the noise seed defaults to one derived from
    the arguments, so results repeat."""
    if seed is None:
        seed = int.from_bytes(hashlib.sha256(f"{text}|{voice}|{speed}".encode()).digest()[:4], "little")
    pcm = espeak_pcm(text, voice=voice, speed=speed, sample_rate=sample_rate)
    return pad_and_noise(pcm, sample_rate=sample_rate, pad=pad, noise_rms=noise_rms, seed=seed)


def write_synthetic_wav(path, text: str, **kwargs) -> str:
    """Write ``synthesize_utterance(text, **kwargs)`` to ``path``; return the path."""
    sample_rate = kwargs.get("sample_rate", SAMPLE_RATE)
    write_wav(path, synthesize_utterance(text, **kwargs), sample_rate)
    return str(path)
