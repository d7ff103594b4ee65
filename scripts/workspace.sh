# Sourced by scripts/setup and scripts/env.sh: WS is the catkin workspace of this checkout.
# It lives outside the repository, one per checkout, unless ASSISTED_LIVING_WS names one.
_al_checkout="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WS="${ASSISTED_LIVING_WS:-${XDG_CACHE_HOME:-$HOME/.cache}/assisted_living/ws-$(printf %s "$_al_checkout" | sha1sum | cut -c1-10)}"
export WS
unset _al_checkout
