# Source me (bash): puts this shell in the project's environment.
#   source scripts/env.sh
# The venv first on PATH, the catkin devel space sourced ($WS, see scripts/workspace.sh),
# ROS_HOME inside the repository (.ros_home).
_al_repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$_al_repo/scripts/workspace.sh"
if [ ! -f "$WS/devel/setup.bash" ]; then
  echo "assisted_living: not set up yet, run $_al_repo/scripts/setup first" >&2
  return 1 2>/dev/null || exit 1
fi
_al_nounset=0; case $- in *u*) _al_nounset=1; set +u;; esac
source "$WS/devel/setup.bash"
[ "$_al_nounset" = 1 ] && set -u
export VIRTUAL_ENV="$_al_repo/.venv"
export PATH="$VIRTUAL_ENV/bin:$PATH"
export ROS_HOME="$_al_repo/.ros_home"
export ASSISTED_LIVING_ROOT="$_al_repo"
export ASSISTED_LIVING_DATA="${ASSISTED_LIVING_DATA:-$(cd "$_al_repo/.." && pwd)/shared/datasets}"
mkdir -p "$ROS_HOME"
unset _al_repo _al_nounset
