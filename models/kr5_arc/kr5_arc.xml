<mujoco model="kr5_arc">
  <compiler angle="radian"/>

  <option timestep="0.001" integrator="implicitfast"/>

  <worldbody>
    <body name="base">
      <geom name="base_geom0" size="0.165 0.165 0.055" pos="0 0 0.055" type="box" contype="0" conaffinity="0" group="2" rgba="0.2 0.2 0.22 1" mass="25.457171559453467"/>
      <geom name="base_geom1" size="0.14 0.025" pos="0 0 0.135" quat="0.7071067811865476 -0 0 -0.7071067811865475" type="cylinder" contype="0" conaffinity="0" group="2" rgba="0.2 0.2 0.22 1" mass="6.542828440546535"/>
      <body name="link1">
        <joint name="joint1" range="-2.705260340591211 2.705260340591211" limited="true"/>
        <geom name="link1_geom0" size="0.15 0.039999999999999994" pos="0 0 0.2" quat="0.7071067811865476 -0 0 -0.7071067811865475" type="cylinder" contype="0" conaffinity="0" group="2" rgba="1 0.45 0 1" mass="9.46036501826927"/>
        <geom name="link1_geom1" size="0.1 0.1063014581273465" pos="0.11 0 0.32" quat="0.6619245981807289 -0.2487083157501585 0.2487083157501585 -0.661924598180729" type="capsule" contype="0" conaffinity="0" group="2" rgba="1 0.45 0 1" mass="18.181573300854623"/>
        <geom name="link1_geom2" size="0.1 0.07" pos="0.18 -0.07 0.4" quat="0.5 -0.5 -0.5 -0.5" type="cylinder" contype="0" conaffinity="0" group="2" rgba="1 0.45 0 1" mass="7.358061680876101"/>
        <body name="link2" pos="0.18 0 0.4" quat="0.7071067811865476 -0.7071067811865475 0 0">
          <joint name="joint2" range="-3.141592653589793 1.1344640137963142" limited="true"/>
          <geom name="link2_geom0" size="0.095 0.085" pos="0 0 0.085" quat="0.7071067811865476 -0 0 -0.7071067811865475" type="cylinder" contype="0" conaffinity="0" group="2" rgba="1 0.45 0 1" mass="6.023516940834675"/>
          <geom name="link2_geom1" size="0.075 0.3" pos="0.3 0 0.1" quat="0.7071067811865476 0 0.7071067811865475 0" type="capsule" contype="0" conaffinity="0" group="2" rgba="1 0.45 0 1" mass="15.45875701778493"/>
          <geom name="link2_geom2" size="0.08 0.07" pos="0.6 0 0.1" quat="0.7071067811865476 -0 0 -0.7071067811865475" type="cylinder" contype="0" conaffinity="0" group="2" rgba="1 0.45 0 1" mass="3.5177260413803935"/>
          <body name="link3" pos="0.6 0 0">
            <joint name="joint3" range="-1.8325957145940461 1.1868238913561442" limited="true"/>
            <geom name="link3_geom0" size="0.085 0.06" pos="0 0 -0.03" quat="0.7071067811865476 -0 0 -0.7071067811865475" type="cylinder" contype="0" conaffinity="0" group="2" rgba="1 0.45 0 1" mass="4.329407848196081"/>
            <geom name="link3_geom1" size="0.08 0.06" pos="0.06 0 0" quat="0.7071067811865476 0 0.7071067811865475 0" type="capsule" contype="0" conaffinity="0" group="2" rgba="1 0.45 0 1" mass="7.24397653031501"/>
            <geom name="link3_geom2" size="0.075 0.1" pos="0.12 0.15 0" quat="0.5 -0.5 -0.5 -0.5" type="capsule" contype="0" conaffinity="0" group="2" rgba="1 0.45 0 1" mass="8.42661562148891"/>
            <body name="link4" pos="0.12 0 0" quat="0.7071067811865476 0.7071067811865475 0 0">
              <joint name="joint4" range="-6.1086523819801535 6.1086523819801535" limited="true"/>
              <geom name="link4_geom0" size="0.06 0.14" pos="0 0 -0.41000000000000003" quat="0 0.7071067811865476 0.7071067811865475 0" type="capsule" contype="0" conaffinity="0" group="2" rgba="1 0.45 0 1" mass="10"/>
              <body name="link5" pos="0 0 -0.62" quat="0.7071067811865476 -0.7071067811865475 0 0">
                <joint name="joint5" range="-2.2689280275926285 2.2689280275926285" limited="true"/>
                <geom name="link5_geom0" size="0.055 0.06" quat="0.7071067811865476 -0 0 -0.7071067811865475" type="cylinder" contype="0" conaffinity="0" group="2" rgba="1 0.45 0 1" mass="2.318562874251497"/>
                <geom name="link5_geom1" size="0.045 0.035" pos="0 0.035 0" quat="0.5 -0.5 -0.5 -0.5" type="capsule" contype="0" conaffinity="0" group="2" rgba="1 0.45 0 1" mass="1.681437125748503"/>
                <body name="link6" quat="0.7071067811865476 0.7071067811865475 0 0">
                  <joint name="joint6" range="-6.1086523819801535 6.1086523819801535" limited="true"/>
                  <geom name="link6_geom0" size="0.04 0.0175" pos="0 0 -0.0975" quat="0 0.7071067811865476 0.7071067811865475 0" type="cylinder" contype="0" conaffinity="0" group="2" rgba="0.2 0.2 0.22 1" mass="1"/>
                  <body name="flange" pos="0 0 -0.115" quat="6.123233995736766e-17 1 0 0">
                    <site name="attachment_site" group="5" rgba="0.1 0.8 0.1 1"/>
                    <body name="fixture">
                      <geom name="fixture_geom0" size="0.045 0.035 0.03" pos="0.03 0.02 0.03" type="box" contype="0" conaffinity="0" group="2" rgba="0.75 0.75 0.78 1" mass="0.34208144796380086"/>
                      <geom name="fixture_geom1" size="0.02 0.02 0.02" pos="0.06 0.04 0.08" type="box" contype="0" conaffinity="0" group="2" rgba="0.75 0.75 0.78 1" mass="0.057918552036199104"/>
                      <geom name="smr" size="0.00635" pos="0.06 0.04 0.1" quat="0.7071067811865476 -0 0 -0.7071067811865475" contype="0" conaffinity="0" group="1" rgba="0.9 0.9 0.95 1" mass="0.001"/>
                      <geom name="photo_0" size="0.003 0.0002" pos="0.08 0.04 0.08" quat="0.7071067811865476 0 0.7071067811865475 0" type="cylinder" contype="0" conaffinity="0" group="1" rgba="1 1 1 1" mass="0.001"/>
                      <geom name="photo_1" size="0.003 0.0002" pos="0.06 0.06 0.08" quat="0.5 -0.5 -0.5 -0.5" type="cylinder" contype="0" conaffinity="0" group="1" rgba="1 1 1 1" mass="0.001"/>
                      <geom name="photo_2" size="0.003 0.0002" pos="0.039999999999999994 0.04 0.08" quat="0.7071067811865476 0 -0.7071067811865475 -0" type="cylinder" contype="0" conaffinity="0" group="1" rgba="1 1 1 1" mass="0.001"/>
                      <geom name="photo_3" size="0.003 0.0002" pos="0.06 0.02 0.08" quat="0.5 0.5 0.5 -0.5" type="cylinder" contype="0" conaffinity="0" group="1" rgba="1 1 1 1" mass="0.001"/>
                      <site name="smr" size="0.002 0.002 0.002" pos="0.06 0.04 0.1" quat="0.7071067811865476 -0 0 -0.7071067811865475" group="4"/>
                      <site name="photo_0" size="0.002 0.002 0.002" pos="0.08 0.04 0.08" quat="0.7071067811865476 0 0.7071067811865475 0" group="4"/>
                      <site name="photo_1" size="0.002 0.002 0.002" pos="0.06 0.06 0.08" quat="0.5 -0.5 -0.5 -0.5" group="4"/>
                      <site name="photo_2" size="0.002 0.002 0.002" pos="0.039999999999999994 0.04 0.08" quat="0.7071067811865476 0 -0.7071067811865475 -0" group="4"/>
                      <site name="photo_3" size="0.002 0.002 0.002" pos="0.06 0.02 0.08" quat="0.5 0.5 0.5 -0.5" group="4"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="actuator1" joint="joint1" ctrlrange="-2.705260340591211 2.705260340591211" ctrllimited="true" biastype="affine" gainprm="1000000" biasprm="0 -1000000 -12000"/>
    <general name="actuator2" joint="joint2" ctrlrange="-3.141592653589793 1.1344640137963142" ctrllimited="true" biastype="affine" gainprm="1500000" biasprm="0 -1500000 -12000"/>
    <general name="actuator3" joint="joint3" ctrlrange="-1.8325957145940461 1.1868238913561442" ctrllimited="true" biastype="affine" gainprm="700000" biasprm="0 -700000 -3500"/>
    <general name="actuator4" joint="joint4" ctrlrange="-6.1086523819801535 6.1086523819801535" ctrllimited="true" biastype="affine" gainprm="80000" biasprm="0 -80000 -250"/>
    <general name="actuator5" joint="joint5" ctrlrange="-2.2689280275926285 2.2689280275926285" ctrllimited="true" biastype="affine" gainprm="60000" biasprm="0 -60000 -120"/>
    <general name="actuator6" joint="joint6" ctrlrange="-6.1086523819801535 6.1086523819801535" ctrllimited="true" biastype="affine" gainprm="30000" biasprm="0 -30000 -25"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0 -1.5707963267948966 0 0 0 0" ctrl="0 -1.5707963267948966 0 0 0 0"/>
  </keyframe>
</mujoco>
