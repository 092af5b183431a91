<?xml version="1.0" encoding="UTF-8"?>
<OpenSimDocument Version="40000">
  <!-- reserve actuators of the thoracoscapular model (opensim/ref_so_thoracoscapular.py):
       one CoordinateActuator per free coordinate; optimal forces ours
       (100 N·m thorax rotations, 10 N·m the others), controls unbounded -->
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
        <optimal_force>10</optimal_force>
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
      </CoordinateActuator>
      <CoordinateActuator name="clav_elev_reserve">
        <coordinate>clav_elev</coordinate>
        <optimal_force>10</optimal_force>
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
      </CoordinateActuator>
      <CoordinateActuator name="scapula_abduction_reserve">
        <coordinate>scapula_abduction</coordinate>
        <optimal_force>10</optimal_force>
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
      </CoordinateActuator>
      <CoordinateActuator name="scapula_elevation_reserve">
        <coordinate>scapula_elevation</coordinate>
        <optimal_force>10</optimal_force>
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
      </CoordinateActuator>
      <CoordinateActuator name="scapula_upward_rot_reserve">
        <coordinate>scapula_upward_rot</coordinate>
        <optimal_force>10</optimal_force>
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
      </CoordinateActuator>
      <CoordinateActuator name="scapula_winging_reserve">
        <coordinate>scapula_winging</coordinate>
        <optimal_force>10</optimal_force>
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
      </CoordinateActuator>
      <CoordinateActuator name="plane_elv_reserve">
        <coordinate>plane_elv</coordinate>
        <optimal_force>10</optimal_force>
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
      </CoordinateActuator>
      <CoordinateActuator name="shoulder_elv_reserve">
        <coordinate>shoulder_elv</coordinate>
        <optimal_force>10</optimal_force>
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
      </CoordinateActuator>
      <CoordinateActuator name="axial_rot_reserve">
        <coordinate>axial_rot</coordinate>
        <optimal_force>10</optimal_force>
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
      </CoordinateActuator>
    </objects>
  </ForceSet>
</OpenSimDocument>
