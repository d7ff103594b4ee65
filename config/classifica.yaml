# classifica: online recognition (nodes/classifica). Loaded as ~ params by the launch files.
model_dir: ""              # "" = the package's models/default
base_classifiers: []       # [] = all of the model's (NBC, SVM, kNN); e.g. [NBC, SVM] as on the thesis robot
window_s: 5.0              # decision window, s (thesis: 5 s)
max_gap_s: 0.5             # a gap in the stream longer than this restarts recognition, s
risk_threshold: 0.0        # early risk decision threshold; 0 = the model's
risk_min_s: -1.0           # early risk decision minimum time, s; < 0 = the model's
publish_posterior: true    # publish every frame's posterior on activity_posterior
