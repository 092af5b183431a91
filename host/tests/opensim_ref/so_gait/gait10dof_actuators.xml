<?xml version="1.0" encoding="UTF-8"?>
<OpenSimDocument Version="40000">
  <ForceSet name="gait10dof_Reserve_Actuators">
    <objects>
      <PointActuator name="FX">
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
        <body>pelvis</body>
        <point>-0.034 0 0</point>
        <point_is_global>false</point_is_global>
        <direction>1 0 0</direction>
        <force_is_global>true</force_is_global>
        <optimal_force>1</optimal_force>
      </PointActuator>
      <PointActuator name="FY">
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
        <body>pelvis</body>
        <point>-0.034 0 0</point>
        <point_is_global>false</point_is_global>
        <direction>0 1 0</direction>
        <force_is_global>true</force_is_global>
        <optimal_force>2</optimal_force>
      </PointActuator>
      <TorqueActuator name="MZ">
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
        <bodyA>pelvis</bodyA>
        <bodyB>ground</bodyB>
        <torque_is_global>true</torque_is_global>
        <axis>0 0 1</axis>
        <optimal_force>1</optimal_force>
      </TorqueActuator>
      <CoordinateActuator name="hip_flexion_r_reserve">
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
        <coordinate>hip_flexion_r</coordinate>
        <optimal_force>1</optimal_force>
      </CoordinateActuator>
      <CoordinateActuator name="knee_angle_r_reserve">
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
        <coordinate>knee_angle_r</coordinate>
        <optimal_force>1</optimal_force>
      </CoordinateActuator>
      <CoordinateActuator name="ankle_angle_r_reserve">
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
        <coordinate>ankle_angle_r</coordinate>
        <optimal_force>1</optimal_force>
      </CoordinateActuator>
      <CoordinateActuator name="hip_flexion_l_reserve">
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
        <coordinate>hip_flexion_l</coordinate>
        <optimal_force>1</optimal_force>
      </CoordinateActuator>
      <CoordinateActuator name="knee_angle_l_reserve">
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
        <coordinate>knee_angle_l</coordinate>
        <optimal_force>1</optimal_force>
      </CoordinateActuator>
      <CoordinateActuator name="ankle_angle_l_reserve">
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
        <coordinate>ankle_angle_l</coordinate>
        <optimal_force>1</optimal_force>
      </CoordinateActuator>
      <CoordinateActuator name="lumbar_extension_reserve">
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
        <coordinate>lumbar_extension</coordinate>
        <optimal_force>1</optimal_force>
      </CoordinateActuator>
    </objects>
  </ForceSet>
</OpenSimDocument>
