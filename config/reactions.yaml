# The reaction module's look-up table (thesis section 4.5, figure 4.6).
# Change reactions here, not in code; the format and the safety decisions are in
# docs/reaction.md. The reaction node validates this file at start and exits with every
# problem listed (`assisted-living reactions --check FILE` does the same without ROS).
version: 1

# activity label (as classifica publishes it) -> reaction.
#   monitor:      keep monitoring.
#   warn:         say `text`; the same text is not said again within `repeat_after` s.
#   ask_for_help: ask (`text`, default ask_for_help.question), listen, call for help on a
#                 yes or on silence.
# Optional on every entry: min_confidence (decisions with a lower posterior are only monitored).
activities:
  running:
    action: warn
    text: "Please do not run. Running is not allowed here."
    repeat_after: 30.0
  jumping:
    action: warn
    text: "Please do not jump. Jumping is not allowed here."
    repeat_after: 30.0
  falling down:
    action: ask_for_help
  walking: {action: monitor}
  standing still: {action: monitor}
  working on computer: {action: monitor}
  talking on the phone: {action: monitor}
  sitting down: {action: monitor}

# Labels a model may have beyond the thesis's eight (a typo is an error unless listed here).
extra_labels: []

# A decision whose label the table does not list: `risk_action` when classifica marked it
# is_risk, else `action` (monitor or ask_for_help).
unknown_activity:
  action: monitor
  risk_action: ask_for_help

ask_for_help:
  question: "Do you need help?"
  answer_timeout: 10.0        # s of listening after the question; silence -> call for help
  yes_text: "I am calling for help."
  no_text: "OK, I will keep monitoring."
  no_answer_text: "I did not hear an answer. I am calling for help."
  ask_again_after: 20.0       # s after a "no" during which a new fall decision is not asked again

following:
  start_text: "OK, I will follow you."
  stop_text: "OK, I will stop following you."
  lost_text: "I cannot see you any more. I will stop following."
  cannot_follow_text: "Sorry, I cannot see you, so I cannot follow you."
  failed_text: "Sorry, I cannot follow you now."
  lost_timeout: 10.0          # s without the followed person tracked -> stop following (a step aside and the
                              # search's first turns fit in it: config/navigation.yaml's search)
  tracking_stale_after: 2.5   # s without any tracking_state message counts as not tracked
  require_tracked_person: true  # "follow me" with nobody tracked is refused

# Recogniser phrases (normalised: lower case, letters, apostrophes, single spaces) -> meaning.
# Exact matches only; "no" both answers the help question and stops following. The
# recogniser can only say phrases of config/vocabulary/thesis.yaml ("stop" is not one).
phrases:
  "yes": ["yes", "help", "please help me", "help me", "please help", "yes please",
        "yes help", "yes help me", "yes please help me"]
  "no": ["no"]
  follow: ["follow me", "please follow me"]
  stop_following: ["no", "stop"]

speech:
  timeout: 10.0               # s after which an utterance with no end reported counts as said
  echo_guard: 0.5             # s after the robot's speech during which results count as its own
  ignore_own_speech: true
  listen_while_monitoring: true   # keep the recogniser on in monitoring/following (to hear "follow me")
