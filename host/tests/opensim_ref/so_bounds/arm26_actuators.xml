<?xml version="1.0" encoding="UTF-8"?>
<OpenSimDocument Version="40000">
  <ForceSet name="arm26_actuators">
    <objects>
      <CoordinateActuator name="shoulder_reserve">
        <coordinate>r_shoulder_elev</coordinate>
        <optimal_force>30</optimal_force>
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
      </CoordinateActuator>
      <TorqueActuator name="elbow_motor">
        <bodyA>r_ulna_radius_hand</bodyA>
        <bodyB>r_humerus</bodyB>
        <axis>0.049400010000000001 0.036600010000000002 0.99810825000000003</axis>
        <torque_is_global>false</torque_is_global>
        <optimal_force>20</optimal_force>
        <min_control>-0.03</min_control>
        <max_control>0.03</max_control>
      </TorqueActuator>
      <PointActuator name="hand_push">
        <body>r_ulna_radius_hand</body>
        <point>0 -0.3 0</point>
        <point_is_global>false</point_is_global>
        <direction>0 1 0</direction>
        <force_is_global>true</force_is_global>
        <optimal_force>50</optimal_force>
      </PointActuator>
      <PointActuator name="unused">
        <appliesForce>false</appliesForce>
        <body>r_humerus</body>
      </PointActuator>
    </objects>
  </ForceSet>
</OpenSimDocument>
