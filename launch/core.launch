<launch>
  <!-- The robot-independent core: skeleton stream (tf_listener), recognition (classifica)
       and reaction. Included by robot.launch (real hardware) and home_sim.launch (simulated). -->
  <arg name="model_dir" default="" doc="activity model directory; empty = models/default"/>
  <arg name="sides" default="as_published" doc="tracker left/right convention (docs/skeleton-stream.md)"/>
  <arg name="journal_path" default="" doc="incident journal; empty = $ROS_HOME/assisted_living/incidents.jsonl"/>
  <arg name="output" default="screen"/>
  <arg name="compute_machine" default="" doc="a &lt;machine&gt; name for classifica and reaction (launch/machines.example.launch); '' = this computer"/>

  <!-- Process supervision (docs/architecture.md, "Process faults"): every node here respawns
       respawn_delay s after it dies; each restores what it needs at start (the latched
       tracking_state, the model, the journal's open incidents). -->
  <node pkg="assisted_living" type="tf_listener" name="tf_listener" output="$(arg output)"
        respawn="true" respawn_delay="1">
    <rosparam command="load" file="$(find assisted_living)/config/tf_listener.yaml"/>
    <param name="sides" value="$(arg sides)"/>
  </node>
  <node pkg="assisted_living" type="classifica" name="classifica" output="$(arg output)"
        respawn="true" respawn_delay="1" machine="$(arg compute_machine)">
    <rosparam command="load" file="$(find assisted_living)/config/classifica.yaml"/>
    <param name="model_dir" value="$(arg model_dir)"/>
  </node>
  <node pkg="assisted_living" type="reaction" name="reaction" output="$(arg output)" respawn="true" respawn_delay="1"
        machine="$(arg compute_machine)">
    <rosparam command="load" file="$(find assisted_living)/config/reaction.yaml"/>
    <param name="journal_path" value="$(arg journal_path)"/>
  </node>
</launch>
