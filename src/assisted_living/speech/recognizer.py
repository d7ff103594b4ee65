"""Speech recognition of the vocabulary with pocketsphinx 5 (its wheel ships the US English
acoustic model and dictionary), after the thesis's pocketsphinx recogniser (section 4.5).

``UtteranceSegmenter`` cuts a stream of 16 kHz mono int16 PCM into utterances with
pocketsphinx's voice-activity ``Endpointer``. ``Recognizer`` decodes one utterance against a
JSGF grammar of the vocabulary's phrases and scores it:

* the grammar search always answers with *some* phrase, even for "banana", and pocketsphinx
  gives no posterior in grammar mode (``hyp().prob`` is meaningless there), so
* the confidence is an acoustic likelihood ratio: pocketsphinx normalises every frame's
  senone (tied HMM state) scores by the best one evaluated in that frame, so a word
  segment's acoustic score is (in pocketsphinx's scaled log units) ``sum over its frames of ln p(x | path state) - ln p(x | best
  state)``. ``confidence = exp(mean of that over the phrase's frames)``, in (0, 1]: near 1
  when the phrase's states are the best local match, low when the speech only fits the
  grammar because it had to (out-of-vocabulary words, noise). A free phone loop as the
  competitor was tried (a second, all-phone pass) and added nothing measurable; all-senone
  scoring (``compallsen``) was no better on the espeak-ng tests and slower.

An utterance is accepted only if the grammar reached its end (a whole phrase, not a partial
path) and its confidence is at least ``min_confidence``; otherwise the ``Decoding`` says why
it was rejected, and nothing is guessed.
"""
import math
import warnings
from dataclasses import dataclass
from typing import Iterable, List, Optional

import numpy as np

from .audio import SAMPLE_RATE, SAMPLE_WIDTH, read_wav
from .vocabulary import Vocabulary, build_jsgf

FRAME_RATE = 100  # pocketsphinx feature frames per second
_GRAMMAR = "phrases"


@dataclass(frozen=True)
class Recognition:
    """An accepted utterance: the phrase and its confidence in (0, 1]."""
    text: str
    confidence: float


@dataclass(frozen=True)
class Decoding:
    """The full outcome of decoding one utterance, accepted or not."""
    text: str            # the grammar's best hypothesis, "" if none
    confidence: float    # in [0, 1]; 0 when there was nothing to score
    accepted: bool
    reason: str          # why it was rejected, "" when accepted
    duration: float      # s of audio decoded

    def recognition(self) -> Optional[Recognition]:
        return Recognition(self.text, self.confidence) if self.accepted else None

    def describe(self) -> str:
        verdict = "accepted" if self.accepted else f"rejected ({self.reason})"
        return f"{self.text!r} confidence {self.confidence:.3f} over {self.duration:.2f} s: {verdict}"


def _check_positive(name, value, integer=False):
    kinds = (int,) if integer else (int, float)
    if isinstance(value, bool) or not isinstance(value, kinds) or not math.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be {'an integer' if integer else 'a number'} > 0, not {value!r}")


class UtteranceSegmenter:
    """Splits a PCM stream (any chunk sizes) into utterances with pocketsphinx's VAD
    ``Endpointer``. ``window`` s and ``ratio`` set how much speech (non-speech) in a window
    starts (ends) an utterance; ``vad_mode`` 0-3 is the VAD's aggressiveness; an utterance
    longer than ``max_duration`` s is cut there, so noise cannot grow one without bound."""

    def __init__(self, sample_rate: int = SAMPLE_RATE, window: float = 0.3, ratio: float = 0.9,
                 vad_mode: int = 0, max_duration: float = 10.0):
        from pocketsphinx import Endpointer
        _check_positive("max_duration", max_duration)
        if vad_mode not in (0, 1, 2, 3):
            raise ValueError(f"vad_mode must be 0, 1, 2 or 3, not {vad_mode!r}")
        self.sample_rate = sample_rate
        self.max_bytes = int(max_duration * sample_rate) * SAMPLE_WIDTH
        self._new_endpointer = lambda: Endpointer(window=window, ratio=ratio, vad_mode=vad_mode,
                                                  sample_rate=sample_rate)
        self._endpointer = self._new_endpointer()  # ValueError on an impossible window/ratio
        self._frame_bytes = self._endpointer.frame_bytes
        self._pending = bytearray()
        self._speech: List[bytes] = []
        self._speech_bytes = 0

    @property
    def in_speech(self) -> bool:
        return bool(self._speech)

    def reset(self) -> None:
        """Forget any partial utterance (for example when the robot starts speaking)."""
        self._endpointer = self._new_endpointer()
        self._pending.clear()
        self._speech.clear()
        self._speech_bytes = 0

    def feed(self, pcm) -> List[bytes]:
        """Add PCM bytes; return the utterances completed by them (each PCM bytes)."""
        self._pending.extend(pcm)
        done = []
        fb = self._frame_bytes
        while len(self._pending) >= fb:
            frame = bytes(self._pending[:fb])
            del self._pending[:fb]
            speech = self._endpointer.process(frame)
            if speech is not None:
                self._speech.append(speech)
                self._speech_bytes += len(speech)
            if self._speech and (not self._endpointer.in_speech or self._speech_bytes >= self.max_bytes):
                done.append(self._take())
        return done

    def flush(self) -> List[bytes]:
        """End of stream: the utterance in progress, if any, is complete."""
        done = []
        if self._pending and self._endpointer.in_speech:
            tail = bytes(self._pending) + bytes(self._frame_bytes - len(self._pending))
            speech = self._endpointer.end_stream(tail)
            if speech is not None:
                self._speech.append(speech)
        self._pending.clear()
        if self._speech:
            done.append(self._take())
        self._endpointer = self._new_endpointer()
        return done

    def _take(self) -> bytes:
        utterance = b"".join(self._speech)
        self._speech.clear()
        self._speech_bytes = 0
        return utterance


class Recognizer:
    """Decodes utterances of ``vocabulary`` (a ``Vocabulary``) and accepts those whose
    confidence (module docstring) is at least ``min_confidence``.

    ``dither`` adds +-1 LSB of noise seeded by ``seed`` (the same audio always gives the same
    result): stretches of digital silence, as in synthesised WAVs, otherwise give
    ill-defined features. ``min_words_duration`` s: shorter phrase spans are rejected as clicks.
    ``hmm`` and ``dictionary`` default to the US English model shipped in the pocketsphinx
    wheel."""

    def __init__(self, vocabulary: Vocabulary, min_confidence: float = 0.01,
                 sample_rate: int = SAMPLE_RATE, dither: bool = True, seed: int = 1,
                 min_words_duration: float = 0.1, hmm: Optional[str] = None,
                 dictionary: Optional[str] = None):
        import pocketsphinx
        if not isinstance(vocabulary, Vocabulary):
            raise TypeError("vocabulary must be an assisted_living.speech.Vocabulary")
        if isinstance(min_confidence, bool) or not isinstance(min_confidence, (int, float)) \
                or not 0.0 <= min_confidence <= 1.0:
            raise ValueError(f"min_confidence must be a number in [0, 1], not {min_confidence!r}")
        _check_positive("sample_rate", sample_rate, integer=True)
        _check_positive("min_words_duration", min_words_duration)
        self.vocabulary = vocabulary
        self.min_confidence = float(min_confidence)
        self.sample_rate = sample_rate
        self.min_words_frames = int(round(min_words_duration * FRAME_RATE))
        self.dither, self.seed = bool(dither), int(seed)
        # each utterance is decoded whole, with its own cepstral mean (batch)
        options = dict(lm=None, samprate=sample_rate, cmn="batch", loglevel="FATAL")
        if hmm:
            options["hmm"] = hmm
        if dictionary:
            options["dict"] = dictionary
        try:
            self._decoder = pocketsphinx.Decoder(**options)
        except (ValueError, RuntimeError) as e:
            raise ValueError(f"pocketsphinx cannot start with {options}: {e}") from None
        self._initial_cmn = self._decoder.get_cmn()
        missing = [w for w in vocabulary.words if self._decoder.lookup_word(w) is None]
        if missing:
            raise ValueError(f"words {missing} are not in the pronunciation dictionary "
                             f"{self._decoder.config['dict']}")
        self.grammar = build_jsgf(vocabulary.phrases)
        try:
            self._decoder.add_jsgf_string(_GRAMMAR, self.grammar)
            self._decoder.activate_search(_GRAMMAR)
        except (ValueError, RuntimeError) as e:
            raise ValueError(f"pocketsphinx refused the grammar: {e}\n{self.grammar}") from None
        self._phrases = set(vocabulary.phrases)

    def _search(self, name: str, pcm: bytes):
        d = self._decoder
        d.activate_search(name)
        # no memory of earlier utterances (cepstral mean, noise estimate): same audio, same result
        d.set_cmn(self._initial_cmn)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)  # "unnecessary", yet it resets the noise estimate
            d.start_stream()
        d.start_utt()
        d.process_raw(pcm, full_utt=True)
        d.end_utt()
        hyp = d.hyp()
        if hyp is None:
            return "", []
        return hyp.hypstr, [(s.word, s.start_frame, s.end_frame + 1, s.ascore) for s in d.seg()]

    def decode(self, pcm) -> Decoding:
        """Decode one utterance of 16-bit mono PCM bytes at ``sample_rate``."""
        pcm = bytes(pcm)
        if len(pcm) % SAMPLE_WIDTH:
            raise ValueError(f"PCM of {len(pcm)} bytes is not whole int16 samples")
        duration = len(pcm) / SAMPLE_WIDTH / self.sample_rate

        def rejected(text, reason, confidence=0.0):
            return Decoding(text, confidence, False, reason, duration)

        if duration * FRAME_RATE < self.min_words_frames:
            return rejected("", "too short")
        if self.dither:
            x = np.frombuffer(pcm, dtype="<i2").astype(np.int32)
            x += np.random.default_rng(self.seed).integers(-1, 2, x.size)
            pcm = np.clip(x, -32768, 32767).astype("<i2").tobytes()
        text, segments = self._search(_GRAMMAR, pcm)
        if not text:
            return rejected("", "no phrase of the grammar fits")
        if text not in self._phrases:
            return rejected(text, "incomplete phrase (the grammar's end was not reached)")
        words = [s for s in segments if s[0] in self.vocabulary.words]
        start, end = words[0][1], words[-1][2]
        if end - start < self.min_words_frames:
            return rejected(text, "too short")
        confidence = _senone_ratio_confidence([s for s in segments if start <= s[1] and s[2] <= end],
                                              end - start)
        if confidence < self.min_confidence:
            return rejected(text, f"confidence below {self.min_confidence:g}", confidence)
        return Decoding(text, confidence, True, "", duration)

    def recognize(self, pcm) -> Optional[Recognition]:
        """``Recognition(text, confidence)`` of one utterance, or None if it was rejected."""
        return self.decode(pcm).recognition()

    def decode_stream(self, chunks: Iterable[bytes], segmenter: Optional[UtteranceSegmenter] = None
                      ) -> List[Decoding]:
        """Segment a PCM stream into utterances and decode each."""
        segmenter = segmenter or UtteranceSegmenter(sample_rate=self.sample_rate)
        utterances = []
        for chunk in chunks:
            utterances.extend(segmenter.feed(chunk))
        utterances.extend(segmenter.flush())
        return [self.decode(u) for u in utterances]

    def decode_wav(self, path, segmenter: Optional[UtteranceSegmenter] = None) -> List[Decoding]:
        """Every utterance of a 16-bit PCM WAV file (converted to mono at ``sample_rate``)."""
        pcm = read_wav(path, sample_rate=self.sample_rate)
        step = 1024 * SAMPLE_WIDTH
        return self.decode_stream((pcm[i:i + step] for i in range(0, len(pcm), step)), segmenter)


def _log_score(linear: float) -> float:
    """pocketsphinx's Python API gives acoustic scores as linear likelihoods (exp of the
    log score); a score that underflowed to 0 is -inf."""
    return math.log(linear) if linear > 0 else -math.inf


def _senone_ratio_confidence(phrase_segments, frames: int) -> float:
    """exp(mean per frame of ln p(frame | phrase path) - ln p(frame | best senone)), in [0, 1].

    pocketsphinx normalises the senone scores of every frame by the best one, so a segment's
    acoustic score is already the log ratio against the best-matching acoustic state."""
    ratio = sum(_log_score(s[3]) for s in phrase_segments) / frames
    if math.isnan(ratio) or ratio == -math.inf:
        return 0.0
    return min(1.0, math.exp(ratio))
