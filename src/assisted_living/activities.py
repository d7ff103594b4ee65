"""The activity classes of the thesis (section 3.1.2) and which of them are risk situations."""

WALKING = "walking"
STANDING_STILL = "standing still"
WORKING_ON_COMPUTER = "working on computer"
TALKING_ON_THE_PHONE = "talking on the phone"
SITTING_DOWN = "sitting down"
JUMPING = "jumping"
FALLING_DOWN = "falling down"
RUNNING = "running"

# In the thesis's numbering (1-8 are: daily activities 1-5, risk situations 6-8).
THESIS_ACTIVITIES = (WALKING, STANDING_STILL, WORKING_ON_COMPUTER, TALKING_ON_THE_PHONE,
                     SITTING_DOWN, JUMPING, FALLING_DOWN, RUNNING)
RISK_ACTIVITIES = (FALLING_DOWN, RUNNING, JUMPING)
OTHER = "other"
"""The class of every other movement (bending, kneeling, lying down, getting up...)."""
