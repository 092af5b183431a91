<?xml version="1.0" encoding="UTF-8"?>
<OpenSimDocument Version="40000">
  <ForceSet name="quirk_forces">
    <objects>
      <ExpressionBasedCoordinateForce name="q_1e">
        <coordinate>r_elbow_flex</coordinate>
        <expression>1e*q + 2</expression>
      </ExpressionBasedCoordinateForce>
      <ExpressionBasedCoordinateForce name="q_1e400">
        <coordinate>r_elbow_flex</coordinate>
        <expression>1e400 + 1e-400 + 1e3.4</expression>
      </ExpressionBasedCoordinateForce>
      <ExpressionBasedCoordinateForce name="q_blank">
        <coordinate>r_elbow_flex</coordinate>
        <expression>2 3*q + 1 e2*qdot + 1.5 E-1</expression>
      </ExpressionBasedCoordinateForce>
      <ExpressionBasedCoordinateForce name="q_neg_pow">
        <coordinate>r_elbow_flex</coordinate>
        <expression>-2^2 + 2^3^2 - q^2 + 2*-q + 1--qdot</expression>
      </ExpressionBasedCoordinateForce>
      <ExpressionBasedCoordinateForce name="q_self">
        <coordinate>r_elbow_flex</coordinate>
        <expression>q/q + (q-q) + q*0 + 0^q + q^0 + 0/q</expression>
      </ExpressionBasedCoordinateForce>
      <ExpressionBasedCoordinateForce name="q_powers">
        <coordinate>r_elbow_flex</coordinate>
        <expression>abs(q)^0.5 + (q+1)^-2 + q^4 + (q+1)^-3 + abs(qdot)^2.5 + q^1 + (q+2)^-1 + (q+1)^0.3</expression>
      </ExpressionBasedCoordinateForce>
      <ExpressionBasedCoordinateForce name="q_sub">
        <coordinate>r_elbow_flex</coordinate>
        <expression>a*q + b; a = 2*c; b=3 ; c = qdot</expression>
      </ExpressionBasedCoordinateForce>
      <ExpressionBasedCoordinateForce name="q_trig">
        <coordinate>r_elbow_flex</coordinate>
        <expression>sin(q) + cos(qdot) + sec(q) + csc(q+2) + tan(q/2) + cot(q+1)</expression>
      </ExpressionBasedCoordinateForce>
      <ExpressionBasedCoordinateForce name="q_arc">
        <coordinate>r_elbow_flex</coordinate>
        <expression>asin(q/2) + acos(q/3) + atan(qdot) + sinh(q) + cosh(qdot) + tanh(q*qdot)</expression>
      </ExpressionBasedCoordinateForce>
      <ExpressionBasedCoordinateForce name="q_special">
        <coordinate>r_elbow_flex</coordinate>
        <expression>erf(q) + erfc(qdot) + step(q-0.5) + delta(qdot) + square(q) + cube(qdot) + recip(q+3)</expression>
      </ExpressionBasedCoordinateForce>
      <ExpressionBasedCoordinateForce name="q_minmax">
        <coordinate>r_elbow_flex</coordinate>
        <expression>min(q, qdot) - max(q, -qdot) + abs(q - qdot) + sqrt(abs(qdot)) + log(q + 2) + exp(-q)</expression>
      </ExpressionBasedCoordinateForce>
      <ExpressionBasedCoordinateForce name="q_consts">
        <coordinate>r_elbow_flex</coordinate>
        <expression>(2*q)*3/4 - 5/(q+2) + 7.5e-1*(qdot/2.5)/3 - (-q)*(-qdot) + 1/(1/q)</expression>
      </ExpressionBasedCoordinateForce>
    </objects>
  </ForceSet>
</OpenSimDocument>
