<!-- The recognition and reaction chain of the end-to-end rostests (test/fall_*.test,
     running_warning.test, follow_me.test): tf_listener -> classifica -> reaction -> say
     (file backend) and recognizer (WAV input). The test script starts the fake tracker
     itself, after synthesising its scenario. -->
<launch>
  <arg name="dir"/>
  <arg name="model_dir" default=""/>
  <node pkg="assisted_living" type="tf_listener" name="tf_listener" output="log">
    <rosparam file="$(find assisted_living)/config/tf_listener.yaml" command="load"/>
  </node>
  <node pkg="assisted_living" type="classifica" name="classifica" output="screen" required="true">
    <rosparam file="$(find assisted_living)/config/classifica.yaml" command="load"/>
    <param name="model_dir" value="$(arg model_dir)"/>
  </node>
  <node pkg="assisted_living" type="reaction" name="reaction" output="screen">
    <rosparam file="$(find assisted_living)/config/reaction.yaml" command="load"/>
    <param name="journal_path" value="$(arg dir)/incidents.jsonl"/>
    <rosparam param="notifier_command" subst_value="true">["$(find assisted_living)/test/notify_to_file", "$(arg dir)/notified.jsonl"]</rosparam>
    <param name="alert_repeat_period" value="2.0"/>
  </node>
  <node pkg="assisted_living" type="say" name="say" output="screen">
    <rosparam file="$(find assisted_living)/config/say.yaml" command="load"/>
    <param name="backend" value="file"/>
    <param name="output_dir" value="$(arg dir)/say"/>
  </node>
  <node pkg="assisted_living" type="recognizer" name="recognizer" output="screen">
    <rosparam file="$(find assisted_living)/config/recognizer.yaml" command="load"/>
  </node>
</launch>
