<launch>
  <!-- ROS's own multi-machine launch (docs/multi-machine.md): the robot's computer runs the
       drivers, tf_listener, speech and navigation; classifica and reaction (the DBMM and the
       incident journal) run on a second computer when the robot's own is too weak.
       On both computers: the same workspace (scripts/setup), one master (on the robot), and
         export ROS_MASTER_URI=http://<robot>:11311   ROS_IP=<this computer's own address>
       Then, on the robot:
         roslaunch assisted_living machines.example.launch compute_address:=<second computer> \
             compute_user:=<login there> compute_env_loader:=<its scripts/env-loader>
       roslaunch starts the two nodes there over ssh (the second computer must be in the
       robot's ~/.ssh/known_hosts, with key login), through the env-loader, which sets up
       that computer's ROS environment. Copy this file and put your robot's launch in the
       include below; test/machines.test runs it with the second computer = localhost. -->
  <arg name="compute_address" default="localhost" doc="the second computer, as the robot resolves it"/>
  <arg name="compute_user" default="" doc="the login there ('': the user roslaunch runs as; localhost then needs no ssh)"/>
  <arg name="compute_env_loader" default="$(find assisted_living)/scripts/env-loader"
       doc="on the second computer: sets up ROS and execs its arguments"/>
  <arg name="robot_launch" default="$(find assisted_living)/launch/robot.launch"
       doc="the launch that starts the robot, with a compute_machine argument"/>
  <arg name="model_dir" default=""/>

  <machine name="compute" address="$(arg compute_address)" user="$(arg compute_user)"
           env-loader="$(arg compute_env_loader)" timeout="20" default="never"/>

  <include file="$(arg robot_launch)">
    <arg name="compute_machine" value="compute"/>
    <arg name="model_dir" value="$(arg model_dir)"/>
  </include>
</launch>
