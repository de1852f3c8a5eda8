# Robot description of PAL Robotics' Talos, from the example-robot-data package
# (pip install zmpwalk[robots]). `urdf` names a file of that package.
name: talos
urdf: example-robot-data:talos_data/robots/talos_reduced.urdf
base_frame: base_link
imu_frame: imu_link
com_height: 0.875            # CoM height in the half-sitting posture
step_width: 0.2            # lateral distance between the sole centres of a walk [m]
step_length: 0.2           # default step length [m]
max_step_length: 0.38       # longest step the legs follow at com_height with the knees bent
                           # >= 0.2 rad (zmpwalk.robots.derive.reach) [m]
max_step_width: 0.55        # widest sidestep stance resolved the same way
                           # (zmpwalk.robots.derive.side_reach) [m]
servo: {kp: 30000.0, kd: 400.0}  # MuJoCo joint servos [N m/rad], [N m s/rad], measured to walk
soles:
  left:  {frame: left_sole_link,  length: 0.20, width: 0.12, ankle_ft_frame: leg_left_6_link}
  right: {frame: right_sole_link, length: 0.20, width: 0.12, ankle_ft_frame: leg_right_6_link}
limbs:
  - name: left_leg
    end_frame: left_sole_link
    task: pose
    joints: [leg_left_1_joint, leg_left_2_joint, leg_left_3_joint, leg_left_4_joint, leg_left_5_joint, leg_left_6_joint]
  - name: right_leg
    end_frame: right_sole_link
    task: pose
    joints: [leg_right_1_joint, leg_right_2_joint, leg_right_3_joint, leg_right_4_joint, leg_right_5_joint, leg_right_6_joint]
  - name: left_arm
    end_frame: wrist_left_ft_tool_link
    task: position
    joints: [arm_left_1_joint, arm_left_2_joint, arm_left_4_joint]
  - name: right_arm
    end_frame: wrist_right_ft_tool_link
    task: position
    joints: [arm_right_1_joint, arm_right_2_joint, arm_right_4_joint]
nominal_posture:             # half-sitting (talos.srdf)
  arm_left_1_joint: 0.25847
  arm_left_2_joint: 0.173046
  arm_left_4_joint: -0.525366
  arm_left_7_joint: 0.1
  arm_right_1_joint: -0.25847
  arm_right_2_joint: -0.173046
  arm_right_4_joint: -0.525366
  arm_right_7_joint: 0.1
  leg_left_3_joint: -0.411354
  leg_left_4_joint: 0.859395
  leg_left_5_joint: -0.448041
  leg_right_3_joint: -0.411354
  leg_right_4_joint: 0.859395
  leg_right_5_joint: -0.448041
  torso_2_joint: 0.006761
