"""A node's start-up with a bad configuration: one FATAL line naming the file and the key
(assisted_living.params.config_error_line), then a non-zero exit, no traceback."""
import sys

import rospkg
import rospy

from ..params import config_error_line


def exit_on_bad_config(node: str, error: Exception, key=None, code: int = 2):
    """Log ``error`` as the node's last line (rosout and stderr) and exit with ``code``.

    ``node`` is the script's name (the key of params.NODE_CONFIG_FILES); ``key`` as in
    config_error_line ("" when the message names its own file: a model, a table)."""
    try:
        params = rospy.get_param("~", {})
    except (KeyError, OSError, rospy.ROSException):   # no master: the message alone
        params = {}
    try:
        package_dir = rospkg.RosPack().get_path("assisted_living")
    except rospkg.ResourceNotFound:
        package_dir = ""
    rospy.logfatal(config_error_line(node, error, params if isinstance(params, dict) else {},
                                     rospy.get_name(), package_dir, key))
    sys.exit(code)
