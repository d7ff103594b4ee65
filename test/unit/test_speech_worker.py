"""The recogniser node's worker: everything in order on one thread, WAV files decoded whole,
a full queue drops audio (counted), start / stop and the wait for them."""
import threading

from assisted_living.speech.audio import write_wav
from assisted_living.speech.recognizer import Decoding
from assisted_living.speech.worker import CHUNK_BYTES, RecognizerWorker, wait_for


class FakeListener:
    """Hears "yes" (accepted) once per 3 chunks fed and "mm" (rejected) at each flush."""

    def __init__(self):
        self.calls, self.fed, self.gate = [], 0, None

    def feed(self, pcm):
        self.calls.append(("feed", len(pcm)))
        self.fed += 1
        return [Decoding("yes", 0.9, True, "", 0.3)] if self.fed % 3 == 0 else []

    def flush(self):
        self.calls.append(("flush",))
        return [Decoding("mm", 0.1, False, "low confidence", 0.2)]

    def set_speaking(self, on):
        self.calls.append(("speaking", on))

    def set_listening(self, on):
        self.calls.append(("listening", on))

    def gate_reason(self):
        return self.gate


def _worker(listener, **kwargs):
    decoded, listening, logs = [], [], []
    worker = RecognizerWorker(listener, 16000, decoded.append, listening.append,
                              lambda level, text: logs.append((level, text)), **kwargs)
    return worker, decoded, listening, logs


def _drain(worker):
    """Run the worker until its queue is empty."""
    worker.running = lambda: not worker.work.empty()
    worker.run()


def test_work_is_done_in_the_order_it_came(tmp_path):
    listener = FakeListener()
    worker, decoded, listening, logs = _worker(listener)
    path = tmp_path / "yes.wav"
    write_wav(path, b"\0\0" * 16000)                      # 1 s: 10 chunks of 0.1 s
    worker.speaking(True)
    worker.audio(b"\0" * 100)
    job = worker.wav(str(path))
    switch = worker.set_listening(False)
    _drain(worker)
    kinds = [c[0] for c in listener.calls]
    assert kinds == ["speaking", "feed"] + ["feed"] * 10 + ["flush", "listening"]
    assert listener.calls[2] == ("feed", CHUNK_BYTES)
    result = job.result
    assert result.success and result.texts == ["yes"] * 3 and result.rejected == 1
    assert result.confidences == [0.9] * 3 and result.message == ""
    assert [d.text for d in decoded] == ["yes"] * 3 + ["mm"]     # every decoding, in order
    assert switch.done.is_set() and listening == [False] and ("info", "stopped") in logs


def test_a_gated_or_unreadable_wav_says_why(tmp_path):
    listener = FakeListener()
    listener.gate = "the robot is speaking"
    worker, _, _, logs = _worker(listener)
    path = tmp_path / "a.wav"
    write_wav(path, b"\0\0" * 1600)
    gated, missing = worker.wav(str(path)), worker.wav(str(tmp_path / "none.wav"))
    _drain(worker)
    assert gated.result.success and gated.result.message == "ignored: the robot is speaking"
    assert not missing.result.success and "cannot read WAV" in missing.result.message
    assert any(level == "warn" and "cannot read WAV" in text for level, text in logs)


def test_a_full_queue_drops_audio_and_counts_it():
    worker, _, _, logs = _worker(FakeListener(), max_queue=2)
    for _ in range(5):
        worker.audio(b"\0" * 10)
    assert worker.dropped == 3 and worker.work.qsize() == 2
    assert logs[-1] == ("falling_behind", "falling behind, 3 audio chunks dropped")


def test_waiting_ends_with_the_job_or_at_shutdown():
    worker, _, _, _ = _worker(FakeListener())
    job = worker.set_listening(True)
    assert not wait_for(job, lambda: False, poll_s=0.01)          # shutting down: no answer
    thread = threading.Thread(target=_drain, args=(worker,))
    thread.start()
    assert wait_for(job, lambda: True, poll_s=0.01)
    thread.join()
