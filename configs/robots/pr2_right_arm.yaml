# PR2 base (planar, holonomic x, y, theta) with its right arm: 10 DoF, as in the authors'
# experiments. Everything else (torso, head, left arm, grippers, laser) is locked.
name: pr2_right_arm
description: PR2 omnidirectional base + 7-DoF right arm (example-robot-data URDF and SRDF)
urdf: {package: example-robot-data, path: pr2_description/urdf/pr2.urdf}
srdf: {package: example-robot-data, path: pr2_description/srdf/pr2.srdf}
base: {type: planar}
arm_joints:
  - r_shoulder_pan_joint
  - r_shoulder_lift_joint
  - r_upper_arm_roll_joint
  - r_elbow_flex_joint
  - r_forearm_roll_joint      # continuous
  - r_wrist_flex_joint
  - r_wrist_roll_joint        # continuous
end_effector: r_gripper_tool_frame
locked_joints:
  torso_lift_joint: 0.1
  head_pan_joint: 0.0
  head_tilt_joint: 0.0
  laser_tilt_mount_joint: 0.0
  # Left arm tucked (the SRDF's tuck_left_arm group state).
  l_shoulder_pan_joint: 0.06024
  l_shoulder_lift_joint: 1.24853
  l_upper_arm_roll_joint: 1.78907
  l_elbow_flex_joint: -1.68339
  l_forearm_roll_joint: -1.73434
  l_wrist_flex_joint: -0.0962141
  l_wrist_roll_joint: -0.0864407
  l_gripper_l_finger_joint: 0.0
  l_gripper_l_finger_tip_joint: 0.0
  l_gripper_l_parallel_root_joint: 0.0
  l_gripper_r_finger_joint: 0.0
  l_gripper_r_finger_tip_joint: 0.0
  l_gripper_r_parallel_root_joint: 0.0
  r_gripper_l_finger_joint: 0.0
  r_gripper_l_finger_tip_joint: 0.0
  r_gripper_l_parallel_root_joint: 0.0
  r_gripper_r_finger_joint: 0.0
  r_gripper_r_finger_tip_joint: 0.0
  r_gripper_r_parallel_root_joint: 0.0
postures:
  # The SRDF's tuck_right_arm group state with the shoulder panned 0.13 rad further out:
  # with both arms at the SRDF's tuck values the forearm collision meshes overlap.
  # The basic posture, q_pre of problems 1-4.
  tucked: [-0.15, 1.10728, -1.55669, -2.12441, -1.4175, -1.8417, 0.21436]
  # All joints at zero: the arm stretched straight forward at shoulder height.
  stretched: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  # q_pre of problem 5, the paper's worst case: the arm pointing straight forward and low,
  # upper arm lowered 1.0 rad, forearm horizontal at ~0.55 m (under a 0.7 m table top); the
  # gripper ends 0.76 m in front of the base centre. (Lowered further, the upper arm hits
  # the tucked left arm.)
  low_forward: [0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0]
  # q_pre of problem 6: the arm held out to the front right at shoulder height (panned
  # 0.8 rad out, elbow and wrist bent a little in the horizontal plane). The robot is then
  # at least ~0.85 m wide in every heading (tucked: ~0.68 m), too wide for a 0.78 m corridor.
  side: [-0.8, 0.0, -1.57, -0.5, 0.0, -0.8, 0.0]
# Limits for timing paths into trajectories (hsplan plan writes `trajectory`). The arm's
# velocity limits are the URDF's (2.1-3.6 rad/s); the URDF has no acceleration limits, and
# neither does its SRDF. The values below are conservative choices for a PR2 moving near
# people and furniture (its omnidirectional base is rated to 1 m/s), not measured limits.
limits:
  base_linear_velocity: 0.5       # [m/s]
  base_linear_acceleration: 0.5   # [m/s^2]
  base_angular_velocity: 1.0      # [rad/s]
  base_angular_acceleration: 1.0  # [rad/s^2]
  arm_velocity_scale: 0.5         # half the URDF's joint velocity limits
  arm_acceleration: 2.0           # [rad/s^2]
