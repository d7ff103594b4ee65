# Source me (bash): puts this shell in the project's environment.
#   source scripts/env.sh
# The venv first on PATH, the catkin devel space sourced, ROS_HOME inside the workspace.
_al_repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ ! -f "$_al_repo/.ws/devel/setup.bash" ]; then
  echo "assisted_living: not set up yet, run $_al_repo/scripts/setup first" >&2
  return 1 2>/dev/null || exit 1
fi
_al_nounset=0; case $- in *u*) _al_nounset=1; set +u;; esac
source "$_al_repo/.ws/devel/setup.bash"
[ "$_al_nounset" = 1 ] && set -u
export VIRTUAL_ENV="$_al_repo/.venv"
export PATH="$VIRTUAL_ENV/bin:$PATH"
export ROS_HOME="$_al_repo/.ros_home"
export ASSISTED_LIVING_ROOT="$_al_repo"
export ASSISTED_LIVING_DATA="${ASSISTED_LIVING_DATA:-$(cd "$_al_repo/.." && pwd)/shared/datasets}"
mkdir -p "$ROS_HOME"
unset _al_repo _al_nounset
