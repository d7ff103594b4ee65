# Parameters of nodes/reaction (docs/reaction.md), and the single source of their defaults:
# the node reads this file itself, and its private parameters override it. Load with
#   <rosparam file="$(find assisted_living)/config/reaction.yaml" command="load" ns="reaction"/>
reactions_file: ""            # the look-up table; "" = $(find assisted_living)/config/reactions.yaml
journal_path: ""              # incident journal (JSON lines); "" = $ROS_HOME/assisted_living/incidents.jsonl
notifier_command: []          # argv of the caregiver notifier, e.g. ["/usr/local/bin/notify-caregiver"]; [] = log only
notifier_timeout: 10.0        # s before a notifier run is killed
notify_on_repeat: true        # run the notifier again with every repeated alert
alert_repeat_period: 60.0     # s between repeats of an unacknowledged alert
say_mode: service             # service: blocking say/speak (falls back to the topic); topic: say only
say_service_wait: 0.5         # s to wait for say/speak to be advertised before falling back
service_wait: 1.0             # s to wait for recognizer/start|stop and follower/enable
retry_period: 2.0             # s between retries of a failed recognizer/follower call (the wanted state is kept)
recognizer_service_type: std_srvs/Trigger  # type of recognizer/start and recognizer/stop (std_srvs/Empty also works)
max_activity_age: 3.0         # s; older activity decisions (header.stamp) are dropped as stale
tick_rate: 10.0               # Hz of the state machine's timer
state_publish_rate: 1.0       # Hz of reaction/state besides every change
