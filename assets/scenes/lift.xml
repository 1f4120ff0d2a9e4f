<!-- Physics-only export of robosuite 1.4.1's uncompiled MJCF (env.model.get_xml()) by tools/export_scenes.py.
     Visual-only geoms (contype=conaffinity=0, group=1), their meshes, file textures and unused materials removed.
     Mesh files are relative to robosuite's models/assets/ tree, which assets/ mirrors (meshdir="../").
     robosuite (c) Stanford/UT-Austin et al., MIT licence: see assets/LICENSE-robosuite. -->
<mujoco model="base">
  <compiler angle="radian" meshdir="../" inertiagrouprange="0 0" autolimits="true" />
  <option impratio="20" cone="elliptic" density="1.2" viscosity="0.00002" timestep="0.002" />
  <size nconmax="5000" njmax="5000" />
  <asset>
    <material name="floorplane" reflectance="0.01" shininess="0.0" specular="0.0" />
    <mesh name="robot0_link0" file="robots/panda/meshes/link0.stl" />
    <mesh name="robot0_link1" file="robots/panda/meshes/link1.stl" />
    <mesh name="robot0_link2" file="robots/panda/meshes/link2.stl" />
    <mesh name="robot0_link3" file="robots/panda/meshes/link3.stl" />
    <mesh name="robot0_link4" file="robots/panda/meshes/link4.stl" />
    <mesh name="robot0_link5" file="robots/panda/meshes/link5.stl" />
    <mesh name="robot0_link6" file="robots/panda/meshes/link6.stl" />
    <mesh name="robot0_link7" file="robots/panda/meshes/link7.stl" />
    <mesh name="gripper0_hand" file="grippers/meshes/panda_gripper/hand.stl" />
    <mesh name="gripper0_finger" file="grippers/meshes/panda_gripper/finger.stl" />
  </asset>
  <visual>
    <map znear="0.001" />
  </visual>
  <actuator>
    <motor ctrllimited="true" ctrlrange="-80.0 80.0" joint="robot0_joint1" name="robot0_torq_j1" />
    <motor ctrllimited="true" ctrlrange="-80.0 80.0" joint="robot0_joint2" name="robot0_torq_j2" />
    <motor ctrllimited="true" ctrlrange="-80.0 80.0" joint="robot0_joint3" name="robot0_torq_j3" />
    <motor ctrllimited="true" ctrlrange="-80.0 80.0" joint="robot0_joint4" name="robot0_torq_j4" />
    <motor ctrllimited="true" ctrlrange="-80.0 80.0" joint="robot0_joint5" name="robot0_torq_j5" />
    <motor ctrllimited="true" ctrlrange="-12.0 12.0" joint="robot0_joint6" name="robot0_torq_j6" />
    <motor ctrllimited="true" ctrlrange="-12.0 12.0" joint="robot0_joint7" name="robot0_torq_j7" />
    <position ctrllimited="true" ctrlrange="0.0 0.04" joint="gripper0_finger_joint1" kp="1000" name="gripper0_gripper_finger_joint1" forcelimited="true" forcerange="-20 20" />
    <position ctrllimited="true" ctrlrange="-0.04 0.0" joint="gripper0_finger_joint2" kp="1000" name="gripper0_gripper_finger_joint2" forcelimited="true" forcerange="-20 20" />
  </actuator>
  <worldbody>
    <geom condim="3" group="1" material="floorplane" name="floor" pos="0.0 0.0 0.0" size="3 3 .125" type="plane" />
    <body name="table" pos="0.0 0.0 0.775">
      <geom pos="0 0 0" size="0.4 0.4 0.025" type="box" group="0" name="table_collision" friction="1.0 0.005 0.0001" rgba="0.5 0.5 0 1" />
      <site pos="0.0 0.0 0.025" name="table_top" size="0.001 0.001 0.001" rgba="0 0 0 0" />
    </body>
    <light pos="1.0 1.0 1.5" dir="-0.2 -0.2 -1" specular="0.3 0.3 0.3" directional="true" castshadow="false" />
    <camera mode="fixed" name="frontview" pos="1.6 0.0 1.45" quat="0.56 0.43 0.43 0.56" />
    <camera mode="fixed" name="birdview" pos="-0.2 0.0 3.0" quat="0.7071 0 0 0.7071" />
    <camera mode="fixed" name="agentview" pos="0.5 0.0 1.35" quat="0.653 0.271 0.271 0.653" />
    <camera mode="fixed" name="sideview" pos="-0.05651774593317116 1.2761224129427358 1.4879572214102434" quat="0.009905065491771751 0.006877963156909582 0.5912228352893879 0.806418094001364" />
    <body name="robot0_base" pos="-0.56 0.0 0.912">
      <camera mode="fixed" name="robot0_robotview" pos="1.0 0 0.4" quat="0.653 0.271 0.271 0.653" />
      <inertial diaginertia="0 0 0" mass="0" pos="0 0 0" />
      <body name="robot0_link0" pos="0 0 0">
        <inertial pos="0 0 0.05" mass="4" diaginertia="0.4 0.4 0.4" />
        <geom type="mesh" group="0" mesh="robot0_link0" name="robot0_link0_collision" rgba="0 0.5 0 1" />
        <body name="robot0_link1" pos="0 0 0.333">
          <inertial pos="0 0 -0.07" mass="3" diaginertia="0.3 0.3 0.3" />
          <joint name="robot0_joint1" pos="0 0 0" axis="0 0 1" limited="true" range="-2.8973 2.8973" damping="0.1" frictionloss="0.1" armature="5.0" />
          <geom type="mesh" group="0" mesh="robot0_link1" name="robot0_link1_collision" rgba="0 0.5 0 1" />
          <body name="robot0_link2" pos="0 0 0" quat="0.707107 -0.707107 0 0">
            <inertial pos="0 -0.1 0" mass="3" diaginertia="0.3 0.3 0.3" />
            <joint name="robot0_joint2" pos="0 0 0" axis="0 0 1" limited="true" range="-1.7628 1.7628" damping="0.1" frictionloss="0.1" armature="2.5" />
            <geom type="mesh" group="0" mesh="robot0_link2" name="robot0_link2_collision" rgba="0 0.5 0 1" />
            <body name="robot0_link3" pos="0 -0.316 0" quat="0.707107 0.707107 0 0">
              <inertial pos="0.04 0 -0.05" mass="2" diaginertia="0.2 0.2 0.2" />
              <joint name="robot0_joint3" pos="0 0 0" axis="0 0 1" limited="true" range="-2.8973 2.8973" damping="0.1" frictionloss="0.1" armature="1.6666666666666667" />
              <geom type="mesh" group="0" mesh="robot0_link3" name="robot0_link3_collision" rgba="0 0.5 0 1" />
              <body name="robot0_link4" pos="0.0825 0 0" quat="0.707107 0.707107 0 0">
                <inertial pos="-0.04 0.05 0" mass="2" diaginertia="0.2 0.2 0.2" />
                <joint name="robot0_joint4" pos="0 0 0" axis="0 0 1" limited="true" range="-3.0718 -0.0698" damping="0.1" frictionloss="0.1" armature="1.25" />
                <geom type="mesh" group="0" mesh="robot0_link4" name="robot0_link4_collision" rgba="0 0.5 0 1" />
                <body name="robot0_link5" pos="-0.0825 0.384 0" quat="0.707107 -0.707107 0 0">
                  <inertial pos="0 0 -0.15" mass="2" diaginertia="0.2 0.2 0.2" />
                  <joint name="robot0_joint5" pos="0 0 0" axis="0 0 1" limited="true" range="-2.8973 2.8973" damping="0.1" frictionloss="0.1" armature="1.0" />
                  <geom type="mesh" group="0" mesh="robot0_link5" name="robot0_link5_collision" rgba="0 0.5 0 1" />
                  <body name="robot0_link6" pos="0 0 0" quat="0.707107 0.707107 0 0">
                    <inertial pos="0.06 0 0" mass="1.5" diaginertia="0.1 0.1 0.1" />
                    <joint name="robot0_joint6" pos="0 0 0" axis="0 0 1" limited="true" range="-0.0175 3.7525" damping="0.01" frictionloss="0.1" armature="0.8333333333333334" />
                    <geom type="mesh" group="0" mesh="robot0_link6" name="robot0_link6_collision" rgba="0 0.5 0 1" />
                    <body name="robot0_link7" pos="0.088 0 0" quat="0.707107 0.707107 0 0">
                      <inertial pos="0 0 0.08" mass="0.5" diaginertia="0.05 0.05 0.05" />
                      <joint name="robot0_joint7" pos="0 0 0" axis="0 0 1" limited="true" range="-2.8973 2.8973" damping="0.01" frictionloss="0.1" armature="0.7142857142857143" />
                      <geom type="mesh" group="0" mesh="robot0_link7" name="robot0_link7_collision" rgba="0 0.5 0 1" />
                      <body name="robot0_right_hand" pos="0 0 0.1065" quat="0.924 0 0 -0.383">
                        <inertial pos="0 0 0" mass="0.5" diaginertia="0.05 0.05 0.05" />
                        <camera mode="fixed" name="robot0_eye_in_hand" pos="0.05 0 0" quat="0 0.707108 0.707108 0" fovy="75" />
                        <body name="gripper0_right_gripper" pos="0 0 0" quat="0.707107 0 0 -0.707107">
                          <site name="gripper0_ft_frame" pos="0 0 0" size="0.01 0.01 0.01" rgba="1 0 0 1" type="sphere" group="1" />
                          <inertial pos="0 0 0.17" quat="0.707107 0.707107 0 0" mass="0.3" diaginertia="0.09 0.07 0.05" />
                          <geom pos="0 0 0." quat="0.707107 0 0 0.707107" type="mesh" mesh="gripper0_hand" group="0" name="gripper0_hand_collision" rgba="0 0 0.5 1" />
                          <body name="gripper0_eef" pos="0 0 0.097" quat="1 0 0 0">
                            <site name="gripper0_grip_site" pos="0 0 0" size="0.01 0.01 0.01" rgba="1 0 0 0.5" type="sphere" group="1" />
                            <site name="gripper0_ee_x" pos="0.1 0 0" size="0.005 .1" quat="0.707105  0 0.707108 0 " rgba="1 0 0 0" type="cylinder" group="1" />
                            <site name="gripper0_ee_y" pos="0 0.1 0" size="0.005 .1" quat="0.707105 0.707108 0 0" rgba="0 1 0 0" type="cylinder" group="1" />
                            <site name="gripper0_ee_z" pos="0 0 0.1" size="0.005 .1" quat="1 0 0 0" rgba="0 0 1 0" type="cylinder" group="1" />
                            <site name="gripper0_grip_site_cylinder" pos="0 0 0" size="0.005 10" rgba="0 1 0 0.3" type="cylinder" group="1" />
                          </body>
                          <body name="gripper0_leftfinger" pos="0 0 0.0524" quat="0.707107 0 0 0.707107">
                            <inertial pos="0 0 0.05" mass="0.1" diaginertia="0.01 0.01 0.005" />
                            <joint name="gripper0_finger_joint1" pos="0 0 0" axis="0 1 0" type="slide" limited="true" range="0.0 0.04" damping="100" armature="1.0" frictionloss="1.0" />
                            <geom type="mesh" group="0" conaffinity="1" contype="0" solref="0.02 1" friction="1 0.005 0.0001" condim="4" mesh="gripper0_finger" name="gripper0_finger1_collision" rgba="0 0 0.5 1" />
                            <body name="gripper0_finger_joint1_tip" pos="0 0.0085 0.056">
                              <inertial pos="0 0 0" quat="0 0 0 1" mass="0.01" diaginertia="0.01 0.01 0.01" />
                              <geom size="0.008 0.004 0.008" pos="0 -0.005 -0.015" quat="0 0 0 1" type="box" group="0" solref="0.01 0.5" friction="2 0.05 0.0001" conaffinity="1" contype="1" name="gripper0_finger1_pad_collision" rgba="0 0 0.5 1" />
                            </body>
                          </body>
                          <body name="gripper0_rightfinger" pos="0 0 0.0524" quat="0.707107 0 0 0.707107">
                            <inertial pos="0 0 0.05" mass="0.1" diaginertia="0.01 0.01 0.005" />
                            <joint name="gripper0_finger_joint2" pos="0 0 0" axis="0 1 0" type="slide" limited="true" range="-0.04 0.0" damping="100" armature="1.0" frictionloss="1.0" />
                            <geom quat="0 0 0 1" type="mesh" group="0" conaffinity="1" contype="0" solref="0.02 1" friction="1 0.005 0.0001" condim="4" mesh="gripper0_finger" name="gripper0_finger2_collision" rgba="0 0 0.5 1" />
                            <body name="gripper0_finger_joint2_tip" pos="0 -0.0085 0.056">
                              <inertial pos="0 0 0" quat="0 0 0 1" mass="0.01" diaginertia="0.01 0.01 0.01" />
                              <geom size="0.008 0.004 0.008" pos="0 0.005 -0.015" quat="0 0 0 1" type="box" group="0" solref="0.01 0.5" friction="2 0.05 0.0001" conaffinity="1" contype="1" name="gripper0_finger2_pad_collision" rgba="0 0 0.5 1" />
                            </body>
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="mount0_base" pos="0.0 0.0 0.01">
        <body name="mount0_controller_box" pos="0 0 0">
          <inertial diaginertia="1.71363 1.27988 0.809981" mass="46.64" pos="-0.325 0 -0.38" />
          <geom pos="-0.325 0 -0.38" size="0.11 0.2 0.265" type="box" name="mount0_controller_box_col" rgba="0.5 0.5 0 1" />
        </body>
        <body name="mount0_pedestal_feet" pos="0 0 0">
          <inertial diaginertia="8.16095 9.59375 15.0785" mass="167.09" pos="-0.1225 0 -0.758" />
          <geom pos="-0.1225 0 -0.758" size="0.385 0.35 0.155" type="box" name="mount0_pedestal_feet_col" rgba="0.5 0.5 0 1" />
        </body>
        <body name="mount0_torso" pos="0 0 0">
          <inertial diaginertia="1e-08 1e-08 1e-08" mass="0.0001" pos="0 0 0" />
        </body>
        <body name="mount0_pedestal" pos="0 0 0">
          <inertial diaginertia="6.0869 5.81635 4.20915" mass="60.864" pos="0 0 0" quat="0.659267 -0.259505 -0.260945 0.655692" />
          <geom pos="-0.02 0 -0.29" rgba="0.5 0.5 0 1" size="0.18 0.31" type="cylinder" name="mount0_pedestal_col" />
        </body>
      </body>
    </body>
    <body pos="0 0 0" name="cube_main">
      <geom rgba="0.5 0 0 1" density="1000" friction="1 0.005 0.0001" solref="0.02 1.0" solimp="0.9 0.95 0.001" type="box" size="0.021097627007854648 0.021430378732744837 0.021205526752143287" pos="0 0 0" group="0" name="cube_g0" />
      <joint type="free" name="cube_joint0" />
      <site type="sphere" group="0" pos="0 0 0" size="0.002 0.002 0.002" rgba="1 0 0 1" name="cube_default_site" />
    </body>
  </worldbody>
  <equality>
  </equality>
  <sensor>
    <force name="gripper0_force_ee" site="gripper0_ft_frame" />
    <torque name="gripper0_torque_ee" site="gripper0_ft_frame" />
  </sensor>
  <tendon />
  <contact />
</mujoco>
