<launch>
  <!-- Record the `skeleton` stream to a labelled .alseq (docs/skeleton-stream.md). Ctrl-C saves.
       roslaunch assisted_living record_skeleton.launch output:=$PWD/s01_walking.alseq subject:=s01 activity:=walking -->
  <arg name="output" doc="the .alseq file to write (absolute path)"/>
  <arg name="subject" default="subject01"/>
  <arg name="activity" default="walking"/>
  <node pkg="assisted_living" type="skeleton_recorder" name="skeleton_recorder" output="screen" required="true">
    <rosparam command="load" file="$(find assisted_living)/config/recorder.yaml"/>
    <param name="output" value="$(arg output)"/>
    <param name="subject" value="$(arg subject)"/>
    <param name="activity" value="$(arg activity)"/>
  </node>
</launch>
