<launch>
  <!-- The skeleton stream without a Kinect: fake_tracker replays an .alseq on tf, tf_listener
       turns the frames into assisted_living/Skeleton. docs/skeleton-stream.md -->
  <arg name="sequence_file" doc="the .alseq file to replay"/>
  <arg name="loop" default="true"/>
  <arg name="rate" default="30.0"/>
  <arg name="user_id" default="1"/>
  <arg name="tracking_stop" default="-1.0" doc="s after start; negative: never"/>
  <arg name="second_user" default="false"/>
  <arg name="noise_std" default="0.0"/>
  <arg name="nan_probability" default="0.0"/>
  <arg name="sides" default="as_published"/>
  <arg name="pinned_user_id" default="0"/>
  <arg name="fake" default="true" doc="false: use a real openni_tracker started elsewhere"/>
  <arg name="output" default="screen"/>

  <node if="$(arg fake)" pkg="assisted_living" type="fake_tracker" name="fake_tracker" output="$(arg output)" required="true">
    <rosparam command="load" file="$(find assisted_living)/config/fake_tracker.yaml"/>
    <param name="sequence_file" value="$(arg sequence_file)"/>
    <param name="loop" value="$(arg loop)"/>
    <param name="rate" value="$(arg rate)"/>
    <param name="user_id" value="$(arg user_id)"/>
    <param name="tracking_stop" value="$(arg tracking_stop)"/>
    <param name="second_user" value="$(arg second_user)"/>
    <param name="noise_std" value="$(arg noise_std)"/>
    <param name="nan_probability" value="$(arg nan_probability)"/>
    <param name="sides" value="$(arg sides)"/>
  </node>

  <node pkg="assisted_living" type="tf_listener" name="tf_listener" output="$(arg output)" required="true">
    <rosparam command="load" file="$(find assisted_living)/config/tf_listener.yaml"/>
    <param name="sides" value="$(arg sides)"/>
    <param name="pinned_user_id" value="$(arg pinned_user_id)"/>
  </node>
</launch>
