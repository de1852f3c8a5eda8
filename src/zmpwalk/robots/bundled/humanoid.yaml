# Robot description of the bundled humanoid (zmpwalk_humanoid, 45.8 kg, 1.35 m).
# Paths are relative to this file. Angles [rad], lengths [m].
name: zmpwalk_humanoid
urdf: humanoid.urdf
base_frame: pelvis          # the body frame of the kinematic resolution (root link)
imu_frame: imu
com_height: 0.68            # default walking CoM height above the ground (nominal posture)
step_width: 0.2            # lateral distance between the sole centres of a walk [m]
step_length: 0.2           # default step length [m]
max_step_length: 0.32       # longest step the legs follow at com_height with the knees bent
                           # >= 0.2 rad (zmpwalk.robots.derive.reach) [m]
max_step_width: 0.45        # widest stance of a step [m]; a sidestep resolves to 0.47 m
                           # the same way (zmpwalk.robots.derive.side_reach)
servo: {kp: 30000.0, kd: 400.0}  # MuJoCo joint servos [N m/rad], [N m s/rad], measured to walk
soles:
  left:  {frame: left_sole,  length: 0.22, width: 0.12, ankle_ft_frame: left_ankle_ft}
  right: {frame: right_sole, length: 0.22, width: 0.12, ankle_ft_frame: right_ankle_ft}
limbs:
  - name: left_leg
    end_frame: left_sole
    task: pose              # 6-D task: sole position and orientation
    joints: [left_hip_yaw, left_hip_roll, left_hip_pitch, left_knee, left_ankle_pitch, left_ankle_roll]
  - name: right_leg
    end_frame: right_sole
    task: pose
    joints: [right_hip_yaw, right_hip_roll, right_hip_pitch, right_knee, right_ankle_pitch, right_ankle_roll]
  - name: left_arm
    end_frame: left_hand
    task: position          # 3-D task: hand position
    joints: [left_shoulder_pitch, left_shoulder_roll, left_elbow]
  - name: right_arm
    end_frame: right_hand
    task: position
    joints: [right_shoulder_pitch, right_shoulder_roll, right_elbow]
nominal_posture:            # joints not listed are at 0
  left_hip_pitch: -0.45
  left_knee: 0.9
  left_ankle_pitch: -0.45
  right_hip_pitch: -0.45
  right_knee: 0.9
  right_ankle_pitch: -0.45
  left_shoulder_roll: 0.15
  right_shoulder_roll: -0.15
  left_elbow: -0.4
  right_elbow: -0.4
