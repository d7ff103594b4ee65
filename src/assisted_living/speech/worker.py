"""The recogniser node's one worker thread, without ROS: every change of state and every
decoding runs on it, in the order the node received them (audio chunks, the robot's
speaking flag, start / stop, WAV files), so a decoding never races a gate change."""
import queue
import threading
from dataclasses import dataclass, field
from typing import Callable, List

from .audio import read_wav
from .listener import Listener
from .recognizer import Decoding

CHUNK_BYTES = 3200  # 0.1 s at 16 kHz: WAV files are fed in pieces like a stream
QUEUE_CHUNKS = 2000  # ~200 s of 0.1 s chunks


@dataclass
class WavDecoding:
    """The outcome of one WAV file: the accepted texts and confidences, how many utterances
    were rejected, and a message (why it failed, or why the audio was ignored)."""

    success: bool = False
    message: str = ""
    texts: List[str] = field(default_factory=list)
    confidences: List[float] = field(default_factory=list)
    rejected: int = 0


class Job:
    """A queued request that something waits for: ``done`` is set once ``result`` is in."""

    def __init__(self, argument=None):
        self.argument = argument
        self.done = threading.Event()
        self.result = None

    def finish(self, result=None) -> None:
        self.result = result
        self.done.set()


class RecognizerWorker:
    """Feeds ``listener`` from a queue. ``on_decoding(decoding)`` gets every decoding (the
    node publishes the accepted ones); ``on_listening(on)`` every start / stop;
    ``log(level, text)`` the rest: "info", "warn", or "falling_behind" (a warning that may
    come many times a second). :meth:`run` works until ``running()`` is false."""

    def __init__(self, listener: Listener, sample_rate: int,
                 on_decoding: Callable[[Decoding], None], on_listening: Callable[[bool], None],
                 log: Callable[[str, str], None], running: Callable[[], bool] = lambda: True,
                 max_queue: int = QUEUE_CHUNKS):
        self.listener, self.sample_rate = listener, sample_rate
        self.on_decoding, self.on_listening, self.log, self.running = (on_decoding, on_listening,
                                                                       log, running)
        self.work: "queue.Queue[tuple]" = queue.Queue(maxsize=max_queue)
        self.dropped = 0

    # --- producers (any thread) -----------------------------------------------------------
    def _offer(self, item: tuple) -> None:
        try:
            self.work.put_nowait(item)
        except queue.Full:
            self.dropped += 1
            self.log("falling_behind", f"falling behind, {self.dropped} audio chunks dropped")

    def audio(self, pcm: bytes) -> None:
        """A chunk of audio; dropped (and counted) when the worker is falling behind."""
        self._offer(("pcm", pcm))

    def speaking(self, on: bool) -> None:
        self._offer(("speaking", bool(on)))

    def wav(self, path: str, wait: bool = False) -> Job:
        """Decode a WAV file (the Job's result is a WavDecoding); ``wait``: block while the
        queue is full rather than drop it."""
        job = Job(path)
        if wait:
            self.work.put(("wav", job))
        else:
            self._offer(("wav", job))
        return job

    def set_listening(self, on: bool) -> Job:
        job = Job(bool(on))
        self.work.put(("listening", job))
        return job

    # --- the worker thread ------------------------------------------------------------------
    def run(self) -> None:
        while self.running():
            try:
                kind, item = self.work.get(timeout=0.5)
            except queue.Empty:
                continue
            if kind == "pcm":
                self.publish(self.listener.feed(item))
            elif kind == "speaking":
                self.listener.set_speaking(item)
            elif kind == "listening":
                self.listener.set_listening(item.argument)
                self.on_listening(item.argument)
                self.log("info", "listening" if item.argument else "stopped")
                item.finish()
            elif kind == "wav":
                item.finish(self.decode_wav(item.argument))

    def decode_wav(self, path: str) -> WavDecoding:
        try:
            pcm = read_wav(path, sample_rate=self.sample_rate)
        except ValueError as exc:
            self.log("warn", str(exc))
            return WavDecoding(message=str(exc))
        reason = self.listener.gate_reason()
        decodings = []
        for i in range(0, len(pcm), CHUNK_BYTES):
            decodings += self.listener.feed(pcm[i:i + CHUNK_BYTES])
        decodings += self.listener.flush()
        out = WavDecoding(success=True)
        if reason is not None:
            out.message = f"ignored: {reason}"
            self.log("info", f"{path} ignored ({reason})")
        accepted = self.publish(decodings)
        out.texts = [d.text for d in accepted]
        out.confidences = [d.confidence for d in accepted]
        out.rejected = len(decodings) - len(accepted)
        return out

    def publish(self, decodings: List[Decoding]) -> List[Decoding]:
        for d in decodings:
            self.on_decoding(d)
        return [d for d in decodings if d.accepted]


def wait_for(job: Job, running: Callable[[], bool], poll_s: float = 0.5) -> bool:
    """Wait for ``job`` to finish; False if ``running()`` turns false first."""
    while not job.done.wait(poll_s):
        if not running():
            return False
    return True
