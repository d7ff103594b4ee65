# skeleton_recorder parameters (docs/skeleton-stream.md).
output: ""                         # .alseq path (required; relative paths are from the node's cwd)
subject: subject01
activity: walking                  # the sequence's label and every frame's default label
frame_id: openni_depth_frame
rate_hz: 30.0                      # Hz (> 0): the recorded sequence's nominal rate
autosave_period: 5.0               # s: rewrite the file (atomically) this often; 0: only at the end
