# nodes/recognizer (docs/speech.md). Loaded into the node's private namespace by launch/speech.launch.
vocabulary_file: ""          # "" = the package's config/vocabulary/thesis.yaml
min_confidence: 0.01         # phone-loop likelihood-ratio confidence in [0, 1]; lower is dropped and logged
source: topic                # topic: PCM chunks on `audio`; microphone: PortAudio (python sounddevice + libportaudio2)
sample_rate: 16000           # Hz of the audio topic and the microphone (the shipped model is 16 kHz only)
microphone_device: ""        # PortAudio device name or index; "" = the default input
start_listening: true        # listen from the start; recognizer/start and recognizer/stop switch it
speaking_holdoff: 0.3        # s after say/speaking turns false during which audio is still ignored (echo tail)
vad_mode: 0                  # voice-activity aggressiveness 0-3
vad_window: 0.3              # s of audio a speech/silence decision looks at
vad_ratio: 0.9               # fraction of that window that must be speech (silence) to start (end) an utterance
max_utterance: 10.0          # s; a longer utterance is cut and decoded
dither: true                 # seeded 1/2-bit dither: robust to the digital silence of synthesised WAVs
