# nodes/say (docs/speech.md). Loaded into the node's private namespace by launch/speech.launch.
backend: auto                # auto: sound_play if its messages import, else espeak; or sound_play, espeak, file
voice: en-us                 # espeak-ng voice (espeak, file); for sound_play it goes in SoundRequest.arg2 if not ""
sound_play_voice: ""         # SoundRequest.arg2 (e.g. voice_kal_diphone); "" = sound_play's default
speed: 150                   # espeak-ng words per minute
volume: 1.0                  # SoundRequest.volume, 0..1
words_per_minute: 150.0      # sound_play: speaking time is estimated (the topic reports no end)
output_dir: ""               # file backend: folder for the WAVs; "" = $ROS_HOME/say
realtime: true               # file backend: take as long as the speech lasts (so say/speaking covers it)
max_queue: 20                # texts waiting to be spoken; more are refused
