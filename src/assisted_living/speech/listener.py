"""What nodes/recognizer does with audio, without ROS: gates, segmentation, decoding.

``Listener`` takes PCM chunks from any source and returns the decodings of the utterances
they complete. Audio is ignored (and any partial utterance forgotten) while listening is
stopped, while the robot speaks, and for ``holdoff`` s after it stops speaking (the tail of
its own voice in the room). ``open_microphone`` is the PortAudio source.
"""
import time
from dataclasses import dataclass
from typing import Callable, List, Optional

from .recognizer import Decoding, Recognizer, UtteranceSegmenter


class AudioSourceError(RuntimeError):
    """An audio source cannot be opened or has failed."""


@dataclass
class ListenerCounters:
    ignored_bytes: int = 0      # audio dropped by the gates
    utterances: int = 0         # utterances decoded
    accepted: int = 0


class Listener:
    def __init__(self, recognizer: Recognizer, segmenter: UtteranceSegmenter, holdoff: float = 0.3,
                 listening: bool = True, clock: Callable[[], float] = time.monotonic):
        if holdoff < 0:
            raise ValueError(f"holdoff must be >= 0, not {holdoff!r}")
        self.recognizer = recognizer
        self.segmenter = segmenter
        self.holdoff = holdoff
        self.clock = clock
        self._listening = listening
        self._speaking = False
        self._deaf_until = -float("inf")
        self.counters = ListenerCounters()

    @property
    def listening(self) -> bool:
        return self._listening

    @property
    def speaking(self) -> bool:
        return self._speaking

    def set_listening(self, on: bool) -> None:
        if not on:
            self.segmenter.reset()
        self._listening = bool(on)

    def set_speaking(self, on: bool) -> None:
        """The robot started (``True``) or stopped speaking."""
        if on:
            self.segmenter.reset()
        elif self._speaking:
            self._deaf_until = self.clock() + self.holdoff
        self._speaking = bool(on)

    def gate_reason(self) -> Optional[str]:
        """Why audio is being ignored now, or None if it is heard."""
        if not self._listening:
            return "stopped"
        if self._speaking:
            return "the robot is speaking"
        if self.clock() < self._deaf_until:
            return "the robot has just spoken"
        return None

    def feed(self, pcm) -> List[Decoding]:
        if self.gate_reason() is not None:
            self.counters.ignored_bytes += len(pcm)
            if self.segmenter.in_speech:
                self.segmenter.reset()
            return []
        return self._decode(self.segmenter.feed(pcm))

    def flush(self) -> List[Decoding]:
        """End of a stream (a WAV file): decode the utterance in progress, if any."""
        if self.gate_reason() is not None:
            self.segmenter.reset()
            return []
        return self._decode(self.segmenter.flush())

    def _decode(self, utterances) -> List[Decoding]:
        out = [self.recognizer.decode(u) for u in utterances]
        self.counters.utterances += len(out)
        self.counters.accepted += sum(d.accepted for d in out)
        return out


def open_microphone(on_chunk: Callable[[bytes], None], sample_rate: int = 16000, device=None,
                    block_seconds: float = 0.1):
    """Start capturing 16-bit mono PCM from a PortAudio input (through the ``sounddevice``
    binding that pocketsphinx depends on) and call ``on_chunk(pcm_bytes)`` from PortAudio's
    thread; return the started stream (``stop()``/``close()`` it). AudioSourceError, with
    what is missing, when the binding, the PortAudio library or the device is not there."""
    try:
        import sounddevice
    except ImportError:
        raise AudioSourceError("no PortAudio binding: pip install sounddevice") from None
    except OSError as e:  # the binding is there, the C library is not
        raise AudioSourceError(f"PortAudio is missing ({e}): apt-get install libportaudio2") from None
    if device == "":
        device = None

    def callback(indata, frames, time_info, status):
        on_chunk(bytes(indata))

    try:
        stream = sounddevice.RawInputStream(samplerate=sample_rate, blocksize=int(sample_rate * block_seconds),
                                            dtype="int16", channels=1, device=device, callback=callback)
        stream.start()
    except Exception as e:  # sounddevice.PortAudioError, ValueError for an unknown device
        raise AudioSourceError(f"cannot open microphone {device if device is not None else '(default)'}: {e}") from None
    return stream
