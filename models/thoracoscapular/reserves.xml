<?xml version="1.0" encoding="UTF-8"?>
<OpenSimDocument Version="40000">
  <!-- Reserve actuators for ThoracoscapularShoulderModel.osim, as OpenSim users
       add them (force_set_files, or wmido solve with its actuators option): one CoordinateActuator
       per free rotational coordinate, controls unbounded, in the criterion as a
       muscle's activation (weight 1 in sum a^2), so a torque t costs
       (t / optimal_force)^2. Optimal forces our choice: 100 N·m on the
       thorax rotations (residuals, cheap: the trunk's weight hangs on
       ground_thorax, about 20 N·m, which no muscle should hold), 1 N·m on
       the shoulder girdle's and the GH joint's (reserves, dear: the muscles
       do the work; with 10 N·m they took a third of the GH elevation
       torque, with wmido's own reserves option the thorax residual is as
       dear as a muscle and the muscles co-contract to hold the trunk).
       elbow_flexion and pro_sup are locked in the model; the thorax
       translations are locked too. -->
  <ForceSet name="thoracoscapular_reserves">
    <objects>
      <CoordinateActuator name="ground_thorax_rot_x_reserve">
        <coordinate>ground_thorax_rot_x</coordinate>
        <optimal_force>100</optimal_force>
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
      </CoordinateActuator>
      <CoordinateActuator name="ground_thorax_rot_y_reserve">
        <coordinate>ground_thorax_rot_y</coordinate>
        <optimal_force>100</optimal_force>
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
      </CoordinateActuator>
      <CoordinateActuator name="ground_thorax_rot_z_reserve">
        <coordinate>ground_thorax_rot_z</coordinate>
        <optimal_force>100</optimal_force>
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
      </CoordinateActuator>
      <CoordinateActuator name="clav_prot_reserve">
        <coordinate>clav_prot</coordinate>
        <optimal_force>1</optimal_force>
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
      </CoordinateActuator>
      <CoordinateActuator name="clav_elev_reserve">
        <coordinate>clav_elev</coordinate>
        <optimal_force>1</optimal_force>
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
      </CoordinateActuator>
      <CoordinateActuator name="scapula_abduction_reserve">
        <coordinate>scapula_abduction</coordinate>
        <optimal_force>1</optimal_force>
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
      </CoordinateActuator>
      <CoordinateActuator name="scapula_elevation_reserve">
        <coordinate>scapula_elevation</coordinate>
        <optimal_force>1</optimal_force>
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
      </CoordinateActuator>
      <CoordinateActuator name="scapula_upward_rot_reserve">
        <coordinate>scapula_upward_rot</coordinate>
        <optimal_force>1</optimal_force>
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
      </CoordinateActuator>
      <CoordinateActuator name="scapula_winging_reserve">
        <coordinate>scapula_winging</coordinate>
        <optimal_force>1</optimal_force>
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
      </CoordinateActuator>
      <CoordinateActuator name="plane_elv_reserve">
        <coordinate>plane_elv</coordinate>
        <optimal_force>1</optimal_force>
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
      </CoordinateActuator>
      <CoordinateActuator name="shoulder_elv_reserve">
        <coordinate>shoulder_elv</coordinate>
        <optimal_force>1</optimal_force>
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
      </CoordinateActuator>
      <CoordinateActuator name="axial_rot_reserve">
        <coordinate>axial_rot</coordinate>
        <optimal_force>1</optimal_force>
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
      </CoordinateActuator>
    </objects>
  </ForceSet>
</OpenSimDocument>
