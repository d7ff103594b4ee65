"""A node's registration with the ROS master, kept across a restart of the master.

rospy registers a node's publishers, subscribers and services with the master once (in
``init_node`` and as each is created), and never again. A master restarted on the same port
starts empty: no node, no topic, no service, no parameter. The peer connections that already
exist keep working (they are node to node), but no node started later (a respawned one, a
``rostopic echo``) can find this node, and a respawned node finds no parameter.

``MasterWatch`` polls the master (``lookupService`` of this node's ``~get_loggers``, which
rospy registers with the rest at init, every ``period`` s; not ``lookupNode``: rospy's logging
subscribes to a cached parameter at each log line, so a new master knows the node's URI as
soon as it logs, with none of its topics registered). When the
master answers but no longer knows this node, it is a new master: the watch puts back the
parameters the master held when the node started (only those the new master lacks), registers
every publication, subscription and service of this node again, and hands each subscription
the publishers the new master knows (rospy's own ``publisherUpdate``, which only adds
connections). A master that does not answer changes nothing: the node keeps its connections.
If the re-registration fails, the node logs one line and exits with ``exit_code`` so that
roslaunch respawns it.
"""
import os
import threading
import xmlrpc.client

import rosgraph
import rospy
from rospy.impl.registration import get_service_manager, get_topic_manager

EXIT_CODE = 3


class MasterWatch:
    """Re-register this node with a restarted master (see the module docstring).

    ``start()`` after ``rospy.init_node``: it snapshots the master's parameters and starts a
    daemon thread. ``reregistrations`` counts the new masters handled."""

    def __init__(self, period: float = 1.0, exit_code: int = EXIT_CODE):
        if not (isinstance(period, (int, float)) and period > 0):
            raise ValueError(f"period must be > 0 s, got {period!r}")
        self.period = float(period)
        self.exit_code = exit_code
        self.reregistrations = 0
        self._stop = threading.Event()

    def start(self) -> "MasterWatch":
        self.name = rospy.get_name()
        self.uri = rospy.get_node_uri()
        self.master = rosgraph.Master(self.name)
        try:
            self.params = self.master.getParam("/")
        except (OSError, rosgraph.MasterException):
            self.params = {}
        threading.Thread(target=self._run, name="master_watch", daemon=True).start()
        return self

    def stop(self) -> None:
        self._stop.set()

    def _run(self):
        known, reachable = False, True
        probe = f"{self.name}/get_loggers"
        while not self._stop.wait(self.period) and not rospy.is_shutdown():
            try:
                uri = self.master.lookupService(probe)
                known = known or uri == dict(get_service_manager().get_services()).get(probe)
                if not reachable:
                    rospy.loginfo(f"{self.name}: the ROS master answers again")
                reachable = True
                continue
            except rosgraph.MasterException:
                if not known:   # not registered yet: rospy is still at it
                    continue
            except OSError as exc:
                if reachable:
                    rospy.logwarn(f"{self.name}: the ROS master does not answer ({exc}); keeping the "
                                  "existing connections")
                reachable = False
                continue
            reachable = True
            try:
                counts, restored = self.reregister()
            except (OSError, rosgraph.MasterException, xmlrpc.client.Error) as exc:
                rospy.logfatal(f"{self.name}: the ROS master restarted and re-registering with it "
                               f"failed ({exc}): exiting so that roslaunch respawns this node")
                os._exit(self.exit_code)
            self.reregistrations += 1
            rospy.logwarn(f"{self.name}: the ROS master restarted: registered again "
                          f"{counts[0]} publication(s), {counts[1]} subscription(s), "
                          f"{counts[2]} service(s)"
                          + (f"; put back {restored} parameter(s) it had lost" if restored else ""))

    def reregister(self):
        """Parameters first (a node respawned meanwhile reads them), then every registration.
        Returns ((publications, subscriptions, services), parameters put back)."""
        restored = 0
        for key, value in sorted(self.params.items()):
            if not self.master.hasParam(f"/{key}"):
                self.master.setParam(f"/{key}", value)
                restored += 1
        topics, services = get_topic_manager(), get_service_manager()
        publications, subscriptions = topics.get_publications(), topics.get_subscriptions()
        own = xmlrpc.client.ServerProxy(self.uri)
        for topic, topic_type in publications:
            self.master.registerPublisher(topic, topic_type, self.uri)
        for topic, topic_type in subscriptions:
            publishers = self.master.registerSubscriber(topic, topic_type, self.uri)
            own.publisherUpdate("/master", topic, publishers)
        served = services.get_services()
        for service, service_uri in served:
            self.master.registerService(service, service_uri, self.uri)
        return (len(publications), len(subscriptions), len(served)), restored


def keep_registered(period: float = 1.0) -> MasterWatch:
    """Start a ``MasterWatch`` for this node (call right after ``rospy.init_node``)."""
    return MasterWatch(period).start()
