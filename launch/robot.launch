<launch>
  <!-- On the robot (thesis chapter 4): the Kinect's openni_tracker, sound_play, move_base and the
       base driver are the real ones; this package adds everything else. Start the robot's base
       driver, map/SLAM and move_base yourself (or with your robot's bringup), then:
         roslaunch assisted_living robot.launch
       Nothing here is a stand-in: each node talks to the real parts through their own topics,
       frames and action (README, "What runs where"). -->
  <arg name="model_dir" default=""/>
  <arg name="sides" default="as_published"/>
  <arg name="openni_tracker" default="true" doc="start openni_tracker (package openni_tracker)"/>
  <arg name="sound_play" default="true" doc="start sound_play's soundplay_node"/>
  <arg name="camera_x" default="0.0"/>
  <arg name="camera_z" default="1.0"/>
  <arg name="camera_pitch" default="0.0"/>
  <arg name="compute_machine" default="" doc="run classifica and reaction on this &lt;machine&gt; (launch/machines.example.launch)"/>

  <node if="$(arg openni_tracker)" pkg="openni_tracker" type="openni_tracker" name="openni_tracker" output="screen"
        respawn="true" respawn_delay="2">
    <param name="camera_frame_id" value="openni_depth_frame"/>
  </node>
  <node if="$(arg sound_play)" pkg="sound_play" type="soundplay_node.py" name="soundplay_node" output="screen"
        respawn="true" respawn_delay="1"/>

  <include file="$(find assisted_living)/launch/core.launch">
    <arg name="model_dir" value="$(arg model_dir)"/>
    <arg name="sides" value="$(arg sides)"/>
    <arg name="compute_machine" value="$(arg compute_machine)"/>
  </include>
  <include file="$(find assisted_living)/launch/speech.launch">
    <arg name="say_backend" value="auto"/>
    <arg name="recognizer_source" value="microphone"/>
  </include>
  <include file="$(find assisted_living)/launch/navigation.launch">
    <arg name="use_mock_base" value="false"/>
    <arg name="camera_x" value="$(arg camera_x)"/>
    <arg name="camera_z" value="$(arg camera_z)"/>
    <arg name="camera_pitch" value="$(arg camera_pitch)"/>
  </include>
</launch>
