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
    <camera mode="fixed" name="agentview" pos="0.4837275266036987 0.2505579098815722 1.2639379055124524" quat="0.39713290333747864 0.27807527780532837 0.5016612410545349 0.7164464592933655" />
    <camera mode="fixed" name="sideview" pos="0.4837275266036987 0.2505579098815722 1.2139379055124524" quat="0.39713290333747864 0.27807527780532837 0.5016612410545349 0.7164464592933655" />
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
    <body pos="0 0 0" name="stand_root">
      <joint type="free" name="stand_joint0" />
      <site type="sphere" pos="0 0 0.08" size="0.002" rgba="1 0 0 1" name="stand_mount_site" />
      <site type="sphere" group="0" pos="0 0 0" size="0.002 0.002 0.002" rgba="1 0 0 0" name="stand_default_site" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="50000.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.06 0.07 0.005" pos="0.0 0.0 -0.075" group="0" name="stand_base" />
      <geom quat="0.7071067811865476 0.0 0.0 0.7071067811865475" rgba="0.5 0 0 1" density="50000.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.0005 0.006 0.075" pos="0.0 0.0395 0.005" group="0" name="stand_wall0" />
      <geom quat="1.0 0.0 0.0 0.0" rgba="0.5 0 0 1" density="50000.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.0005 0.006 0.075" pos="-0.0055 0.045 0.005" group="0" name="stand_wall1" />
      <geom quat="0.7071067811865476 0.0 0.0 -0.7071067811865475" rgba="0.5 0 0 1" density="50000.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.0005 0.006 0.075" pos="0.0 0.050499999999999996 0.005" group="0" name="stand_wall2" />
      <geom quat="6.123233995736766e-17 0.0 0.0 1.0" rgba="0.5 0 0 1" density="50000.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.0005 0.006 0.075" pos="0.0055 0.045 0.005" group="0" name="stand_wall3" />
    </body>
    <body pos="0 0 0" name="frame_root">
      <joint type="free" name="frame_joint0" />
      <site type="sphere" pos="-0.0475 0 0.08625" size="0.002" rgba="1 0 0 1" name="frame_hang_site" />
      <site type="sphere" pos="0.04375 0 -0.09" size="0.002" rgba="0 1 0 1" name="frame_mount_site" />
      <site type="sphere" pos="0.04375 0 0.08625" size="0.002" rgba="0 0 1 1" name="frame_intersection_site" />
      <site type="sphere" pos="0.04375 0 -0.13445000000000001" size="0.002" rgba="1 0 0 1" name="frame_tip_site" />
      <site type="sphere" group="0" pos="0 0 0" size="0.002 0.002 0.002" rgba="1 0 0 0" name="frame_default_site" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.00375 0.00375 0.08625" pos="0.04375 0.0 -0.00375" group="0" name="frame_vertical_frame" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.0475 0.00375 0.00375" pos="0.0 0.0 0.08625" group="0" name="frame_horizontal_frame" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.00375 0.00375 0.006" pos="-0.04375 0.0 0.096" group="0" name="frame_hook_frame" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.0127 0.0127 0.03175" pos="0.04375 0.0 0.05249999999999999" group="0" name="frame_grip_frame" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="cylinder" size="0.0032500000000000003 0.0127" pos="0.04375 0.0 -0.1027" group="0" name="frame_tip_cylinder" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.001 0.001 0.00018676470588235294" pos="0.04375 0.0 -0.13426323529411766" group="0" name="frame_tip_cone_0" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.001045 0.001045 0.00018676470588235294" pos="0.04375 0.0 -0.13388970588235294" group="0" name="frame_tip_cone_1" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.00109 0.00109 0.00018676470588235294" pos="0.04375 0.0 -0.13351617647058825" group="0" name="frame_tip_cone_2" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.001135 0.001135 0.00018676470588235294" pos="0.04375 0.0 -0.13314264705882353" group="0" name="frame_tip_cone_3" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.00118 0.00118 0.00018676470588235294" pos="0.04375 0.0 -0.13276911764705884" group="0" name="frame_tip_cone_4" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.001225 0.001225 0.00018676470588235294" pos="0.04375 0.0 -0.13239558823529413" group="0" name="frame_tip_cone_5" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.00127 0.00127 0.00018676470588235294" pos="0.04375 0.0 -0.1320220588235294" group="0" name="frame_tip_cone_6" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.001315 0.001315 0.00018676470588235294" pos="0.04375 0.0 -0.13164852941176472" group="0" name="frame_tip_cone_7" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.00136 0.00136 0.00018676470588235294" pos="0.04375 0.0 -0.131275" group="0" name="frame_tip_cone_8" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.001405 0.001405 0.00018676470588235294" pos="0.04375 0.0 -0.1309014705882353" group="0" name="frame_tip_cone_9" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.0014500000000000001 0.0014500000000000001 0.00018676470588235294" pos="0.04375 0.0 -0.1305279411764706" group="0" name="frame_tip_cone_10" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.001495 0.001495 0.00018676470588235294" pos="0.04375 0.0 -0.13015441176470588" group="0" name="frame_tip_cone_11" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.0015400000000000001 0.0015400000000000001 0.00018676470588235294" pos="0.04375 0.0 -0.1297808823529412" group="0" name="frame_tip_cone_12" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.001585 0.001585 0.00018676470588235294" pos="0.04375 0.0 -0.12940735294117647" group="0" name="frame_tip_cone_13" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.00163 0.00163 0.00018676470588235294" pos="0.04375 0.0 -0.12903382352941178" group="0" name="frame_tip_cone_14" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.001675 0.001675 0.00018676470588235294" pos="0.04375 0.0 -0.12866029411764707" group="0" name="frame_tip_cone_15" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.0017200000000000002 0.0017200000000000002 0.00018676470588235294" pos="0.04375 0.0 -0.12828676470588235" group="0" name="frame_tip_cone_16" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.001765 0.001765 0.00018676470588235294" pos="0.04375 0.0 -0.12791323529411766" group="0" name="frame_tip_cone_17" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.00181 0.00181 0.00018676470588235294" pos="0.04375 0.0 -0.12753970588235294" group="0" name="frame_tip_cone_18" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.001855 0.001855 0.00018676470588235294" pos="0.04375 0.0 -0.12716617647058825" group="0" name="frame_tip_cone_19" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.0019000000000000002 0.0019000000000000002 0.00018676470588235294" pos="0.04375 0.0 -0.12679264705882354" group="0" name="frame_tip_cone_20" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.0019450000000000001 0.0019450000000000001 0.00018676470588235294" pos="0.04375 0.0 -0.12641911764705882" group="0" name="frame_tip_cone_21" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.00199 0.00199 0.00018676470588235294" pos="0.04375 0.0 -0.12604558823529413" group="0" name="frame_tip_cone_22" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.0020350000000000004 0.0020350000000000004 0.00018676470588235294" pos="0.04375 0.0 -0.12567205882352941" group="0" name="frame_tip_cone_23" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.0020800000000000003 0.0020800000000000003 0.00018676470588235294" pos="0.04375 0.0 -0.12529852941176473" group="0" name="frame_tip_cone_24" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.002125 0.002125 0.00018676470588235294" pos="0.04375 0.0 -0.12492500000000001" group="0" name="frame_tip_cone_25" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.00217 0.00217 0.00018676470588235294" pos="0.04375 0.0 -0.1245514705882353" group="0" name="frame_tip_cone_26" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.002215 0.002215 0.00018676470588235294" pos="0.04375 0.0 -0.1241779411764706" group="0" name="frame_tip_cone_27" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.00226 0.00226 0.00018676470588235294" pos="0.04375 0.0 -0.12380441176470589" group="0" name="frame_tip_cone_28" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.002305 0.002305 0.00018676470588235294" pos="0.04375 0.0 -0.12343088235294118" group="0" name="frame_tip_cone_29" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.00235 0.00235 0.00018676470588235294" pos="0.04375 0.0 -0.12305735294117648" group="0" name="frame_tip_cone_30" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.0023950000000000004 0.0023950000000000004 0.00018676470588235294" pos="0.04375 0.0 -0.12268382352941178" group="0" name="frame_tip_cone_31" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.0024400000000000003 0.0024400000000000003 0.00018676470588235294" pos="0.04375 0.0 -0.12231029411764707" group="0" name="frame_tip_cone_32" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.0024850000000000002 0.0024850000000000002 0.00018676470588235294" pos="0.04375 0.0 -0.12193676470588236" group="0" name="frame_tip_cone_33" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.00253 0.00253 0.00018676470588235294" pos="0.04375 0.0 -0.12156323529411765" group="0" name="frame_tip_cone_34" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.002575 0.002575 0.00018676470588235294" pos="0.04375 0.0 -0.12118970588235295" group="0" name="frame_tip_cone_35" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.00262 0.00262 0.00018676470588235294" pos="0.04375 0.0 -0.12081617647058825" group="0" name="frame_tip_cone_36" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.002665 0.002665 0.00018676470588235294" pos="0.04375 0.0 -0.12044264705882354" group="0" name="frame_tip_cone_37" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.00271 0.00271 0.00018676470588235294" pos="0.04375 0.0 -0.12006911764705883" group="0" name="frame_tip_cone_38" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.002755 0.002755 0.00018676470588235294" pos="0.04375 0.0 -0.11969558823529412" group="0" name="frame_tip_cone_39" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.0028000000000000004 0.0028000000000000004 0.00018676470588235294" pos="0.04375 0.0 -0.11932205882352942" group="0" name="frame_tip_cone_40" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.0028450000000000003 0.0028450000000000003 0.00018676470588235294" pos="0.04375 0.0 -0.11894852941176472" group="0" name="frame_tip_cone_41" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.00289 0.00289 0.00018676470588235294" pos="0.04375 0.0 -0.11857500000000001" group="0" name="frame_tip_cone_42" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.002935 0.002935 0.00018676470588235294" pos="0.04375 0.0 -0.1182014705882353" group="0" name="frame_tip_cone_43" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.00298 0.00298 0.00018676470588235294" pos="0.04375 0.0 -0.1178279411764706" group="0" name="frame_tip_cone_44" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.0030250000000000003 0.0030250000000000003 0.00018676470588235294" pos="0.04375 0.0 -0.11745441176470589" group="0" name="frame_tip_cone_45" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.0030700000000000002 0.0030700000000000002 0.00018676470588235294" pos="0.04375 0.0 -0.11708088235294119" group="0" name="frame_tip_cone_46" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.003115 0.003115 0.00018676470588235294" pos="0.04375 0.0 -0.11670735294117648" group="0" name="frame_tip_cone_47" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.00316 0.00316 0.00018676470588235294" pos="0.04375 0.0 -0.11633382352941177" group="0" name="frame_tip_cone_48" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.003205 0.003205 0.00018676470588235294" pos="0.04375 0.0 -0.11596029411764706" group="0" name="frame_tip_cone_49" />
      <geom quat="1 0 0 0" rgba="0.5 0 0 1" density="500.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.0032500000000000003 0.0032500000000000003 0.00018676470588235294" pos="0.04375 0.0 -0.11558676470588236" group="0" name="frame_tip_cone_50" />
    </body>
    <body pos="0 0 0" name="tool_root">
      <joint type="free" damping="0.0005" name="tool_joint0" />
      <site type="sphere" group="0" pos="0 0 0" size="0.002 0.002 0.002" rgba="1 0 0 0" name="tool_default_site" />
      <body pos="-0.09353284327242099 0.0 0.0" name="tool_hole1_root" quat="1 0 0 0">
        <site type="sphere" pos="0 0 0" size="0.002" rgba="1 0 0 1" name="tool_hole1_center" />
        <site type="sphere" group="0" pos="0 0 0" size="0.002 0.002 0.002" rgba="1 0 0 0" name="tool_hole1_default_site" />
        <geom quat="6.123233995736766e-17 0.0 0.0 1.0" rgba="0.5 0 0 1" density="2000.0" friction="0.95 0.3 0.1" solref="0.02 1.0" solimp="0.998 0.998 0.001" condim="4" type="box" size="0.003233578363789504 0.006696960066389071 0.0034999999999999996" pos="-0.012934313455158017 1.5839965572027808e-18 0.0" group="0" name="tool_hole1_hc_0" />
        <geom quat="0.38268343236508984 0.0 0.0 0.9238795325112867" rgba="0.5 0 0 1" density="2000.0" friction="0.95 0.3 0.1" solref="0.02 1.0" solimp="0.998 0.998 0.001" condim="4" type="box" size="0.003233578363789504 0.006696960066389071 0.0034999999999999996" pos="-0.009145940754134637 0.009145940754134638 0.0" group="0" name="tool_hole1_hc_1" />
        <geom quat="0.7071067811865476 0.0 0.0 0.7071067811865475" rgba="0.5 0 0 1" density="2000.0" friction="0.95 0.3 0.1" solref="0.02 1.0" solimp="0.998 0.998 0.001" condim="4" type="box" size="0.003233578363789504 0.006696960066389071 0.0034999999999999996" pos="7.919982786013904e-19 0.012934313455158017 0.0" group="0" name="tool_hole1_hc_2" />
        <geom quat="0.9238795325112867 0.0 0.0 0.3826834323650898" rgba="0.5 0 0 1" density="2000.0" friction="0.95 0.3 0.1" solref="0.02 1.0" solimp="0.998 0.998 0.001" condim="4" type="box" size="0.003233578363789504 0.006696960066389071 0.0034999999999999996" pos="0.009145940754134638 0.009145940754134637 0.0" group="0" name="tool_hole1_hc_3" />
        <geom quat="1.0 0.0 0.0 0.0" rgba="0.5 0 0 1" density="2000.0" friction="0.95 0.3 0.1" solref="0.02 1.0" solimp="0.998 0.998 0.001" condim="4" type="box" size="0.003233578363789504 0.006696960066389071 0.0034999999999999996" pos="0.012934313455158017 0.0 0.0" group="0" name="tool_hole1_hc_4" />
        <geom quat="0.9238795325112867 0.0 0.0 -0.3826834323650898" rgba="0.5 0 0 1" density="2000.0" friction="0.95 0.3 0.1" solref="0.02 1.0" solimp="0.998 0.998 0.001" condim="4" type="box" size="0.003233578363789504 0.006696960066389071 0.0034999999999999996" pos="0.009145940754134638 -0.009145940754134637 0.0" group="0" name="tool_hole1_hc_5" />
        <geom quat="0.7071067811865476 0.0 0.0 -0.7071067811865475" rgba="0.5 0 0 1" density="2000.0" friction="0.95 0.3 0.1" solref="0.02 1.0" solimp="0.998 0.998 0.001" condim="4" type="box" size="0.003233578363789504 0.006696960066389071 0.0034999999999999996" pos="7.919982786013904e-19 -0.012934313455158017 0.0" group="0" name="tool_hole1_hc_6" />
        <geom quat="0.38268343236508984 0.0 0.0 -0.9238795325112867" rgba="0.5 0 0 1" density="2000.0" friction="0.95 0.3 0.1" solref="0.02 1.0" solimp="0.998 0.998 0.001" condim="4" type="box" size="0.003233578363789504 0.006696960066389071 0.0034999999999999996" pos="-0.009145940754134637 -0.009145940754134638 0.0" group="0" name="tool_hole1_hc_7" />
      </body>
      <body pos="0.09288060233744357 0.0 0.0" name="tool_hole2_root" quat="1 0 0 0">
        <site type="sphere" pos="0 0 0" size="0.002" rgba="1 0 0 1" name="tool_hole2_center" />
        <site type="sphere" group="0" pos="0 0 0" size="0.002 0.002 0.002" rgba="1 0 0 0" name="tool_hole2_default_site" />
        <geom quat="6.123233995736766e-17 0.0 0.0 1.0" rgba="0.5 0 0 1" density="2000.0" friction="0.95 0.3 0.1" solref="0.02 1.0" solimp="0.998 0.998 0.001" condim="4" type="box" size="0.0023096988312782166 0.005740251485476347 0.0034999999999999996" pos="-0.011548494156391085 1.4142826403596255e-18 0.0" group="0" name="tool_hole2_hc_0" />
        <geom quat="0.38268343236508984 0.0 0.0 0.9238795325112867" rgba="0.5 0 0 1" density="2000.0" friction="0.95 0.3 0.1" solref="0.02 1.0" solimp="0.998 0.998 0.001" condim="4" type="box" size="0.0023096988312782166 0.005740251485476347 0.0034999999999999996" pos="-0.008166018530477354 0.008166018530477354 0.0" group="0" name="tool_hole2_hc_1" />
        <geom quat="0.7071067811865476 0.0 0.0 0.7071067811865475" rgba="0.5 0 0 1" density="2000.0" friction="0.95 0.3 0.1" solref="0.02 1.0" solimp="0.998 0.998 0.001" condim="4" type="box" size="0.0023096988312782166 0.005740251485476347 0.0034999999999999996" pos="7.071413201798128e-19 0.011548494156391085 0.0" group="0" name="tool_hole2_hc_2" />
        <geom quat="0.9238795325112867 0.0 0.0 0.3826834323650898" rgba="0.5 0 0 1" density="2000.0" friction="0.95 0.3 0.1" solref="0.02 1.0" solimp="0.998 0.998 0.001" condim="4" type="box" size="0.0023096988312782166 0.005740251485476347 0.0034999999999999996" pos="0.008166018530477354 0.008166018530477354 0.0" group="0" name="tool_hole2_hc_3" />
        <geom quat="1.0 0.0 0.0 0.0" rgba="0.5 0 0 1" density="2000.0" friction="0.95 0.3 0.1" solref="0.02 1.0" solimp="0.998 0.998 0.001" condim="4" type="box" size="0.0023096988312782166 0.005740251485476347 0.0034999999999999996" pos="0.011548494156391085 0.0 0.0" group="0" name="tool_hole2_hc_4" />
        <geom quat="0.9238795325112867 0.0 0.0 -0.3826834323650898" rgba="0.5 0 0 1" density="2000.0" friction="0.95 0.3 0.1" solref="0.02 1.0" solimp="0.998 0.998 0.001" condim="4" type="box" size="0.0023096988312782166 0.005740251485476347 0.0034999999999999996" pos="0.008166018530477354 -0.008166018530477354 0.0" group="0" name="tool_hole2_hc_5" />
        <geom quat="0.7071067811865476 0.0 0.0 -0.7071067811865475" rgba="0.5 0 0 1" density="2000.0" friction="0.95 0.3 0.1" solref="0.02 1.0" solimp="0.998 0.998 0.001" condim="4" type="box" size="0.0023096988312782166 0.005740251485476347 0.0034999999999999996" pos="7.071413201798128e-19 -0.011548494156391085 0.0" group="0" name="tool_hole2_hc_6" />
        <geom quat="0.38268343236508984 0.0 0.0 -0.9238795325112867" rgba="0.5 0 0 1" density="2000.0" friction="0.95 0.3 0.1" solref="0.02 1.0" solimp="0.998 0.998 0.001" condim="4" type="box" size="0.0023096988312782166 0.005740251485476347 0.0034999999999999996" pos="-0.008166018530477354 -0.008166018530477354 0.0" group="0" name="tool_hole2_hc_7" />
      </body>
      <body pos="0.0 0.0 0.0" name="tool_handle_main" quat="1 0 0 0">
        <geom rgba="0.5 0 0 1" density="2000.0" friction="0.95 0.3 0.1" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.0825 0.00875 0.0016" pos="0 0 0" group="0" name="tool_handle_g0" />
        <site type="sphere" group="0" pos="0 0 0" size="0.002 0.002 0.002" rgba="1 0 0 1" name="tool_handle_default_site" />
      </body>
      <body pos="0.0 0.0 0.0" name="tool_grip_main" quat="0.7071067811865476 0.0 0.7071067811865476 0.0">
        <geom rgba="0.5 0 0 1" density="2000.0" friction="1.0 0.005 0.0001" solref="0.02 1.0" solimp="0.998 0.998 0.001" type="box" size="0.015 0.015 0.04" pos="0 0 0" group="0" name="tool_grip_g0" />
        <site type="sphere" group="0" pos="0 0 0" size="0.002 0.002 0.002" rgba="1 0 0 1" name="tool_grip_default_site" />
      </body>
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
