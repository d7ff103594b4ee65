<!-- The robot of the process-fault rostests (test/process_faults_*.test): the package's own
     launch files, with their respawn settings, around a fake_tracker that replays a person
     marching on the spot 3.5 m in front of the Kinect (the follower, enabled, keeps driving
     towards them). test/test_process_faults starts it, then kills its nodes one by one. -->
<launch>
  <arg name="dir"/>
  <arg name="sequence_file"/>
  <arg name="model_dir" default=""/>
  <arg name="core" default="true" doc="classifica and reaction (tf_listener runs always)"/>
  <arg name="speech" default="true"/>
  <arg name="navigation" default="true"/>

  <node pkg="assisted_living" type="fake_tracker" name="fake_tracker" output="log">
    <rosparam command="load" file="$(find assisted_living)/config/fake_tracker.yaml"/>
    <param name="sequence_file" value="$(arg sequence_file)"/>
  </node>
  <include if="$(arg core)" file="$(find assisted_living)/launch/core.launch">
    <arg name="model_dir" value="$(arg model_dir)"/>
    <arg name="journal_path" value="$(arg dir)/incidents.jsonl"/>
    <arg name="output" value="log"/>
  </include>
  <node unless="$(arg core)" pkg="assisted_living" type="tf_listener" name="tf_listener" output="log"
        respawn="true" respawn_delay="1">
    <rosparam command="load" file="$(find assisted_living)/config/tf_listener.yaml"/>
  </node>
  <include if="$(arg speech)" file="$(find assisted_living)/launch/speech.launch">
    <arg name="say_backend" value="file"/>
    <arg name="say_output_dir" value="$(arg dir)/say"/>
    <arg name="say_realtime" value="false"/>
  </include>
  <include if="$(arg navigation)" file="$(find assisted_living)/launch/navigation.launch">
    <arg name="follower_enabled" value="true"/>
  </include>
</launch>
