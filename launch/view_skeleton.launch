<launch>
  <!-- rviz with the skeleton: tf frames and skeleton_markers, fixed frame openni_depth_frame.
       With sequence_file set, also starts the fake skeleton stream. -->
  <arg name="sequence_file" default=""/>
  <arg name="rviz_config" default="$(find assisted_living)/config/skeleton.rviz"/>
  <include if="$(eval sequence_file != '')" file="$(find assisted_living)/launch/skeleton_stream.launch">
    <arg name="sequence_file" value="$(arg sequence_file)"/>
  </include>
  <node pkg="rviz" type="rviz" name="rviz" args="-d $(arg rviz_config)" required="true"/>
</launch>
