<launch>
  <!-- The speech side of the reaction module (thesis section 4.5, figure 4.5): say (text to
       speech) and recognizer (pocketsphinx on the thesis vocabulary). See docs/speech.md.
       On a robot with sound_play: run sound_play's soundplay_node yourself, backend auto picks it.
       Without speakers: say_backend:=file writes a WAV per utterance into say_output_dir.
       With a microphone: recognizer_source:=microphone (needs libportaudio2). -->
  <arg name="say" default="true" doc="run nodes/say"/>
  <arg name="recognizer" default="true" doc="run nodes/recognizer"/>
  <arg name="say_backend" default="auto" doc="auto, sound_play, espeak or file"/>
  <arg name="say_output_dir" default="" doc="file backend folder; empty = $ROS_HOME/say"/>
  <arg name="say_realtime" default="true" doc="file backend: take as long as the speech lasts"/>
  <arg name="recognizer_source" default="topic" doc="topic (PCM on audio) or microphone"/>
  <arg name="vocabulary_file" default="$(find assisted_living)/config/vocabulary/thesis.yaml"/>
  <arg name="say_config" default="$(find assisted_living)/config/say.yaml"/>
  <arg name="recognizer_config" default="$(find assisted_living)/config/recognizer.yaml"/>
  <arg name="speaking_topic" default="say/speaking" doc="what the recogniser listens to for the robot's own voice"/>

  <!-- Both respawn respawn_delay s after they die (docs/architecture.md, "Process faults"). -->
  <node if="$(arg say)" pkg="assisted_living" type="say" name="say" output="screen"
        respawn="true" respawn_delay="1">
    <rosparam command="load" file="$(arg say_config)"/>
    <param name="backend" value="$(arg say_backend)"/>
    <param name="output_dir" value="$(arg say_output_dir)"/>
    <param name="realtime" value="$(arg say_realtime)"/>
  </node>

  <node if="$(arg recognizer)" pkg="assisted_living" type="recognizer" name="recognizer" output="screen"
        respawn="true" respawn_delay="1">
    <rosparam command="load" file="$(arg recognizer_config)"/>
    <param name="source" value="$(arg recognizer_source)"/>
    <param name="vocabulary_file" value="$(arg vocabulary_file)"/>
    <remap from="say/speaking" to="$(arg speaking_topic)"/>
  </node>
</launch>
