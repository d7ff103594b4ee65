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

# The help dialogue (docs/reaction.md, "A "no" alone never ends a fall"): a yes or silence
# calls for help; a "no" is asked again, and the dialogue ends without help only after a
# second "no" AND an upright decision from frames after the fall, within get_up_timeout.
ask_for_help:
  question: "Do you need help?"
  answer_timeout: 10.0        # s of listening after the question; silence -> call for help
  yes_text: "I am calling for help."
  no_text: "OK, I will keep monitoring."   # said when the dialogue ends without help
  no_answer_text: "I did not hear an answer. I am calling for help."
  # After the first "no". Worded so that "yes" still means help and "no" still means no help
  # ("Are you sure you are all right?" would swap them).
  confirm_question: "I want to be sure. Do you need help?"
  confirm_timeout: 10.0       # s of listening after confirm_question; silence -> call for help
  get_up_text: "OK. I will call for help if I do not see you get up."  # a second "no", not seen up yet
  get_up_timeout: 30.0        # s from the fall decision; not seen up by then -> help, whatever was said
  not_up_text: "I cannot see you get up. I am calling for help."
  # Decisions that show the person up; only one decided from frames after the fall counts.
  upright_activities: [walking, standing still, sitting down, working on computer, talking on the phone]
  # After help was called, the person not seen up since (an upright decision from frames after
  # the fall): a new fall decision is the same incident, not asked again; this long after the
  # call it is asked again, a new incident (a long lie).
  still_down_ask_again_after: 120.0   # s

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
# Exact matches only; "no" both answers the help question and stops following. Every phrase
# must be one of the recogniser's grammar (config/vocabulary/thesis.yaml): the node checks
# it at start and exits on a phrase the recogniser can never say.
phrases:
  "yes": ["yes", "help", "please help me", "help me", "please help", "yes please",
        "yes help", "yes help me", "yes please help me"]
  "no": ["no"]
  follow: ["follow me", "please follow me"]
  stop_following: ["no"]

speech:
  timeout: 10.0               # s after which an utterance with no end reported counts as said
  echo_guard: 0.5             # s after the robot's speech during which results count as its own
  ignore_own_speech: true
  listen_while_monitoring: true   # keep the recogniser on in monitoring/following (to hear "follow me")
