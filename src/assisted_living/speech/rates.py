"""`assisted-living speech-rates`: the recogniser's rate on espeak-ng WAVs of the vocabulary.

For every phrase of the vocabulary and every espeak-ng voice and speed, a WAV is synthesised
(``synthetic.write_synthetic_wav``) into a temporary folder and decoded from the file, as
``nodes/recognizer`` does. A phrase counts as recognised when the WAV gives exactly one
accepted utterance whose text is the phrase. Out-of-vocabulary utterances show how often the
confidence threshold lets a wrong phrase through.
"""
import os
import tempfile
import time
from dataclasses import dataclass
from typing import Dict, List, Sequence, Tuple

from .synthetic import RATE_SPEEDS, RATE_VOICES, write_synthetic_wav

#: Out-of-vocabulary utterances, some close to the vocabulary ("yellow", "nose", "hello me").
OUT_OF_VOCABULARY = ("banana", "hello", "good morning", "maybe", "what time is it", "I am fine",
                     "yellow", "nose", "okay", "thank you", "go away", "coffee",
                     "where is my phone", "never", "yesterday", "the weather is nice today")


@dataclass(frozen=True)
class Trial:
    phrase: str
    voice: str
    speed: int
    heard: Tuple[str, ...]        # accepted texts
    decoded: Tuple[str, ...]      # best grammar texts, accepted or not
    confidences: Tuple[float, ...]
    cpu_seconds: float = 0.0      # CPU time of decoding the WAV (reading, segmenting, decoding)

    @property
    def recognised(self) -> bool:
        return self.heard == (self.phrase,)


def run_trials(recognizer, phrases: Sequence[str], voices: Sequence[str] = RATE_VOICES,
               speeds: Sequence[int] = RATE_SPEEDS, folder=None) -> List[Trial]:
    """Synthesise, write and decode every phrase in every voice and speed."""
    own = folder is None
    folder = tempfile.mkdtemp(prefix="al-speech-rates-") if own else os.fspath(folder)
    trials = []
    try:
        for phrase in phrases:
            for voice in voices:
                for speed in speeds:
                    name = f"{phrase.replace(' ', '_')}-{voice.replace('+', '_')}-{speed}.wav"
                    path = write_synthetic_wav(os.path.join(folder, name), phrase, voice=voice, speed=speed)
                    cpu = time.process_time()
                    decodings = recognizer.decode_wav(path)
                    cpu = time.process_time() - cpu
                    trials.append(Trial(phrase, voice, speed,
                                        tuple(d.text for d in decodings if d.accepted),
                                        tuple(d.text for d in decodings),
                                        tuple(round(d.confidence, 4) for d in decodings), cpu))
                    if own:
                        os.unlink(path)
    finally:
        if own:
            os.rmdir(folder)
    return trials


def rate_by_phrase(trials: Sequence[Trial]) -> Dict[str, Tuple[int, int]]:
    """``{phrase: (recognised, trials)}`` in phrase order."""
    out: Dict[str, Tuple[int, int]] = {}
    for t in trials:
        ok, n = out.get(t.phrase, (0, 0))
        out[t.phrase] = (ok + t.recognised, n + 1)
    return out


def format_table(trials: Sequence[Trial], oov_trials: Sequence[Trial] = ()) -> str:
    voices = sorted({(t.voice, t.speed) for t in trials}, key=lambda vs: (RATE_VOICES.index(vs[0])
                    if vs[0] in RATE_VOICES else 99, vs[1]))
    head = ["phrase"] + [f"{v}@{s}" for v, s in voices] + ["rate"]
    rows = []
    for phrase, (ok, n) in rate_by_phrase(trials).items():
        cells = []
        for v, s in voices:
            t = next(t for t in trials if t.phrase == phrase and (t.voice, t.speed) == (v, s))
            cells.append("ok" if t.recognised else ("/".join(t.heard) or "-"))
        rows.append([phrase] + cells + [f"{ok}/{n} ({100 * ok / n:.0f}%)"])
    total_ok = sum(t.recognised for t in trials)
    rows.append(["all phrases"] + [""] * len(voices) + [f"{total_ok}/{len(trials)} ({100 * total_ok / len(trials):.1f}%)"])
    widths = [max(len(r[i]) for r in [head] + rows) for i in range(len(head))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)) for r in [head] + rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    lines.append("(cell: ok, or what was accepted instead; '-' = nothing accepted)")
    if oov_trials:
        accepted = [t for t in oov_trials if t.heard]
        lines.append(f"out of vocabulary: {len(accepted)}/{len(oov_trials)} "
                     f"({100 * len(accepted) / len(oov_trials):.0f}%) utterances accepted as a phrase"
                     + (": " + ", ".join(f"{t.phrase!r}->{'/'.join(t.heard)!r}" for t in accepted[:12])
                        + (" ..." if len(accepted) > 12 else "") if accepted else ""))
    return "\n".join(lines)


def add_arguments(parser):
    parser.add_argument("--vocabulary", default=None,
                        help="vocabulary YAML (default: the package's config/vocabulary/thesis.yaml)")
    parser.add_argument("--voices", nargs="+", default=list(RATE_VOICES), help="espeak-ng voices")
    parser.add_argument("--speeds", nargs="+", type=int, default=list(RATE_SPEEDS),
                        help="espeak-ng speeds, words per minute")
    parser.add_argument("--min-confidence", type=float, default=None,
                        help="acceptance threshold (default: config/recognizer.yaml's min_confidence)")
    parser.add_argument("--no-oov", action="store_true", help="skip the out-of-vocabulary utterances")


def _package_file(*parts):
    return os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", *parts)


def run(args) -> int:
    import yaml
    from .recognizer import Recognizer
    from .vocabulary import Vocabulary
    vocabulary = Vocabulary.load(args.vocabulary or _package_file("config", "vocabulary", "thesis.yaml"))
    threshold = args.min_confidence
    if threshold is None:
        with open(_package_file("config", "recognizer.yaml"), encoding="utf-8") as f:
            threshold = yaml.safe_load(f)["min_confidence"]
    recognizer = Recognizer(vocabulary, min_confidence=threshold)
    trials = run_trials(recognizer, vocabulary.phrases, args.voices, args.speeds)
    oov = [] if args.no_oov else run_trials(recognizer, OUT_OF_VOCABULARY, args.voices, args.speeds)
    print(f"recogniser on espeak-ng WAVs (16 kHz, 0.3 s padding, -70 dBFS noise floor), "
          f"min_confidence {threshold:g}")
    print(format_table(trials, oov))
    cpu = [t.cpu_seconds for t in list(trials) + list(oov)]
    print(f"decoding CPU time per WAV (0.6-3 s of audio): mean {sum(cpu) / len(cpu) * 1000:.0f} ms, "
          f"max {max(cpu) * 1000:.0f} ms")
    return 0
