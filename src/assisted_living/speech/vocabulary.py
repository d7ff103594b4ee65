"""The recogniser's vocabulary and the JSGF grammar built from it (thesis section 4.5).

The thesis's pocketsphinx recogniser knew the words "no", "yes", "please", "help", "follow"
and "me", and combinations such as "please help me". Here the words and the accepted
phrases live in a YAML file (config/vocabulary/thesis.yaml); ``build_jsgf`` turns them into
a JSGF grammar whose top rule accepts exactly those phrases.
"""
import os
import re
from dataclasses import dataclass
from typing import Sequence, Tuple

import yaml

_WORD = re.compile(r"^[a-z][a-z']*$")


def normalise_phrase(text: str) -> str:
    """Lower case, single spaces, letters and apostrophes only ("Please, help me!" ->
    "please help me"), the form of the grammar, of recognizer/output and of reactions.yaml."""
    text = re.sub(r"[^a-z' ]+", " ", str(text).lower())
    return " ".join(text.split())


@dataclass(frozen=True)
class Vocabulary:
    """``words`` the recogniser knows and the ``phrases`` (word sequences) it accepts."""
    words: Tuple[str, ...]
    phrases: Tuple[str, ...]

    def __post_init__(self):
        words = tuple(self.words)
        phrases = tuple(self.phrases)
        if not words:
            raise ValueError("vocabulary: no words")
        for w in words:
            if not isinstance(w, str) or not _WORD.match(w):
                raise ValueError(f"vocabulary: word {w!r} is not lower-case letters (and ')")
        if len(set(words)) != len(words):
            raise ValueError(f"vocabulary: repeated words in {list(words)}")
        if not phrases:
            raise ValueError("vocabulary: no phrases")
        seen = set()
        for p in phrases:
            if not isinstance(p, str) or normalise_phrase(p) != p or not p:
                raise ValueError(f"vocabulary: phrase {p!r} is not normalised "
                                 "(lower case, words separated by one space)")
            unknown = [w for w in p.split() if w not in words]
            if unknown:
                raise ValueError(f"vocabulary: phrase {p!r} uses {unknown}, not in words {list(words)}")
            if p in seen:
                raise ValueError(f"vocabulary: phrase {p!r} listed twice")
            seen.add(p)
        object.__setattr__(self, "words", words)
        object.__setattr__(self, "phrases", phrases)

    @classmethod
    def from_mapping(cls, data, source: str = "vocabulary") -> "Vocabulary":
        if not isinstance(data, dict) or set(data) != {"words", "phrases"}:
            raise ValueError(f"{source}: expected a mapping with exactly the keys words and phrases")
        if not isinstance(data["words"], list) or not isinstance(data["phrases"], list):
            raise ValueError(f"{source}: words and phrases must be lists")
        try:
            return cls(tuple(data["words"]), tuple(data["phrases"]))
        except ValueError as e:
            raise ValueError(f"{source}: {e}") from None

    @classmethod
    def load(cls, path) -> "Vocabulary":
        """Read a vocabulary YAML file (``words: [...]``, ``phrases: [...]``)."""
        try:
            with open(path, encoding="utf-8") as f:
                data = yaml.safe_load(f)
        except (OSError, yaml.YAMLError) as e:
            raise ValueError(f"cannot read vocabulary {path}: {e}") from None
        return cls.from_mapping(data, source=str(path))


def vocabulary_file(path: str, package_dir: str) -> str:
    """The recogniser's vocabulary file: ``path`` (its ``~vocabulary_file``), or the package's
    config/vocabulary/thesis.yaml when ``path`` is empty."""
    return path or os.path.join(package_dir, "config", "vocabulary", "thesis.yaml")


def build_jsgf(phrases: Sequence[str], grammar_name: str = "assisted_living") -> str:
    """A JSGF grammar whose public rule ``<utterance>`` accepts exactly one of ``phrases``."""
    phrases = list(phrases)
    if not phrases:
        raise ValueError("build_jsgf: no phrases")
    for p in phrases:
        if not isinstance(p, str) or normalise_phrase(p) != p or not p:
            raise ValueError(f"build_jsgf: phrase {p!r} is not normalised")
    if not re.match(r"^[A-Za-z_][A-Za-z0-9_]*$", grammar_name):
        raise ValueError(f"build_jsgf: grammar name {grammar_name!r} is not an identifier")
    return ("#JSGF V1.0;\n"
            f"grammar {grammar_name};\n\n"
            "public <utterance> = " + " | ".join(phrases) + ";\n")
