"""Speech without ROS: vocabulary and grammar, recogniser, segmentation, speech output.

Used by nodes/say and nodes/recognizer (docs/speech.md). pocketsphinx is imported only
when a recogniser or segmenter is made.
"""
from .audio import SAMPLE_RATE, AudioStats, audio_stats, read_wav, wav_stats, write_wav
from .recognizer import Decoding, Recognition, Recognizer, UtteranceSegmenter
from .tts import (EspeakBackend, SoundPlayBackend, SpeechError, Speaker, Utterance,
                  WavFileBackend, estimate_speech_duration)
from .vocabulary import Vocabulary, build_jsgf, normalise_phrase

__all__ = ["SAMPLE_RATE", "AudioStats", "audio_stats", "read_wav", "wav_stats", "write_wav",
           "Decoding", "Recognition", "Recognizer", "UtteranceSegmenter",
           "EspeakBackend", "SoundPlayBackend", "SpeechError", "Speaker", "Utterance",
           "WavFileBackend", "estimate_speech_duration",
           "Vocabulary", "build_jsgf", "normalise_phrase"]
