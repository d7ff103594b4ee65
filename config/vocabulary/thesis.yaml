# The recogniser's vocabulary (thesis section 4.5): "no", "yes", "please", "help", "follow",
# "me", and the combinations of them that the grammar accepts. The grammar is built from
# this file in code (assisted_living.speech.vocabulary); every phrase may use only `words`,
# and every word must be in the pronunciation dictionary.
# The phrases cover those that config/reactions.yaml gives a meaning to: the reaction node
# checks it at start and exits on a table phrase missing here (docs/reaction.md).
words: ["no", "yes", "please", "help", "follow", "me"]
phrases:
  - "yes"
  - "no"
  - "help"
  - "please"
  - "help me"
  - "please help"
  - "please help me"
  - "yes please"
  - "yes help"
  - "yes help me"
  - "yes please help me"
  - "follow me"
  - "please follow me"
