        <Ligament name="elbow_posterior">
          <GeometryPath name="path">
            <PathPointSet>
              <objects>
                <PathPoint name="elbow_posterior-P1">
                  <socket_parent_frame>/bodyset/r_humerus</socket_parent_frame>
                  <location>-0.02 -0.24 -0.012</location>
                </PathPoint>
                <PathPoint name="elbow_posterior-P2">
                  <socket_parent_frame>/bodyset/r_ulna_radius_hand</socket_parent_frame>
                  <location>-0.0219 0.0105 -0.0008</location>
                </PathPoint>
              </objects>
            </PathPointSet>
            <PathWrapSet>
              <objects>
                <PathWrap name="elbow_posterior-wrap">
                  <wrap_object>TRI</wrap_object>
                  <method>hybrid</method>
                  <range>-1 -1</range>
                </PathWrap>
              </objects>
            </PathWrapSet>
          </GeometryPath>
          <resting_length>0.05</resting_length>
          <pcsa_force>150</pcsa_force>
        </Ligament>
        <Ligament name="cross_arm">
          <GeometryPath name="path">
            <PathPointSet>
              <objects>
                <PathPoint name="cross_arm-P1">
                  <socket_parent_frame>/bodyset/base</socket_parent_frame>
                  <location>-0.05 -0.02 0.14</location>
                </PathPoint>
                <PathPoint name="cross_arm-P2">
                  <socket_parent_frame>/bodyset/r_humerus</socket_parent_frame>
                  <location>0.02 -0.2 0.0</location>
                </PathPoint>
                <PathPoint name="cross_arm-P3">
                  <socket_parent_frame>/bodyset/r_ulna_radius_hand</socket_parent_frame>
                  <location>0.01 -0.05 0.02</location>
                </PathPoint>
              </objects>
            </PathPointSet>
          </GeometryPath>
          <resting_length>0.3</resting_length>
          <pcsa_force>80</pcsa_force>
          <force_length_curve>
            <PiecewiseLinearFunction>
              <x>0 1 1.05 1.2 2</x>
              <y>0 0 0.2 1 1.5</y>
            </PiecewiseLinearFunction>
          </force_length_curve>
        </Ligament>
        <PointToPointSpring name="forearm_spring">
          <socket_body1>/bodyset/r_humerus</socket_body1>
          <socket_body2>/bodyset/r_ulna_radius_hand</socket_body2>
          <point1>0.01 -0.1 0.03</point1>
          <point2>0.01 -0.12 0.02</point2>
          <stiffness>400</stiffness>
          <rest_length>0.26</rest_length>
        </PointToPointSpring>
        <BushingForce name="elbow_bushing">
          <socket_frame1>humerus_bushing</socket_frame1>
          <socket_frame2>forearm_bushing</socket_frame2>
          <frames>
            <PhysicalOffsetFrame name="humerus_bushing">
              <socket_parent>/bodyset/r_humerus</socket_parent>
              <translation>0.0061 -0.2904 -0.0123</translation>
              <orientation>0.1 0.2 -0.3</orientation>
            </PhysicalOffsetFrame>
            <PhysicalOffsetFrame name="forearm_bushing">
              <socket_parent>/bodyset/r_ulna_radius_hand</socket_parent>
              <translation>0.002 0.004 -0.001</translation>
              <orientation>-0.2 0.15 0.25</orientation>
            </PhysicalOffsetFrame>
          </frames>
          <rotational_stiffness>0.8 1.2 0.6</rotational_stiffness>
          <translational_stiffness>2000 3000 2500</translational_stiffness>
          <rotational_damping>0.3 0.2 0.1</rotational_damping>
          <translational_damping>20 30 25</translational_damping>
        </BushingForce>
