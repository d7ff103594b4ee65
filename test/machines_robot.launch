<!-- The "robot" of test/machines.test: fake_tracker replays a generated walk, and core.launch
     runs tf_listener here and classifica and reaction on ~compute_machine. -->
<launch>
  <arg name="compute_machine"/>
  <arg name="model_dir" default=""/>
  <arg name="sequence_file" value="$(optenv ROS_HOME /tmp)/machines_walk.alseq"/>
  <param name="machines_sequence_generated" command="$(find assisted_living)/test/unit/skeleton_fixtures.py $(arg sequence_file) 90"/>
  <node pkg="assisted_living" type="fake_tracker" name="fake_tracker" output="screen">
    <rosparam command="load" file="$(find assisted_living)/config/fake_tracker.yaml"/>
    <param name="sequence_file" value="$(arg sequence_file)"/>
  </node>
  <include file="$(find assisted_living)/launch/core.launch">
    <arg name="model_dir" value="$(arg model_dir)"/>
    <arg name="compute_machine" value="$(arg compute_machine)"/>
    <arg name="journal_path" value="$(optenv ROS_HOME /tmp)/machines_incidents.jsonl"/>
  </include>
</launch>
