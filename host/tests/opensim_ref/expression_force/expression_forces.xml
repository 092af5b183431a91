<?xml version="1.0" encoding="UTF-8"?>
<OpenSimDocument Version="40000">
  <ForceSet name="expression_forces">
    <objects>
      <ExpressionBasedCoordinateForce name="shoulder_poly">
        <coordinate>r_shoulder_elev</coordinate>
        <expression>-4*(q-0.25) + 1.5*q^2 - 0.6*q^3</expression>
      </ExpressionBasedCoordinateForce>
      <ExpressionBasedCoordinateForce name="elbow_limit">
        <coordinate>r_elbow_flex</coordinate>
        <expression>-0.5*step(q-1.1)*(exp(5*(q-1.1))-1) - 0.2*qdot</expression>
      </ExpressionBasedCoordinateForce>
      <ExpressionBasedCoordinateForce name="elbow_trig">
        <coordinate>r_elbow_flex</coordinate>
        <expression>max(-1.5, min(2, 2.5*sin(2*q) - 0.4*cos(q)*qdot + atan(qdot)/3))</expression>
      </ExpressionBasedCoordinateForce>
    </objects>
  </ForceSet>
</OpenSimDocument>
