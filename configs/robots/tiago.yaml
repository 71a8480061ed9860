# Made by `hsplan robots init` (seed 0, 10000 arm samples, always >= 0.95).
# Disabled pairs, as MoveIt's setup assistant finds them: adjacent in the kinematic
# tree, in collision at the default posture, in collision in (almost) every sample,
# or in none.
name: tiago
description: "made by hsplan robots init from tiago_description/robots/tiago_no_hand.urdf"
urdf: {package: example-robot-data, path: tiago_description/robots/tiago_no_hand.urdf}
base: {type: planar, drive: differential}
arm_joints:
  - arm_1_joint
  - arm_2_joint
  - arm_3_joint
  - arm_4_joint
  - arm_5_joint
  - arm_6_joint
  - arm_7_joint
end_effector: arm_tool_link
# The other joints, locked as the pairs were analysed: run init again after
# changing them.
locked_joints:
  torso_lift_joint: 0.0
  head_1_joint: 0.0
  head_2_joint: 0.0
  wheel_left_joint: 0.0
  wheel_right_joint: 0.0
postures:
  zero: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # footprint radius 0.817 m
  tucked: [0.12098, -1.45917, -0.02505, 2.35619, -0.03029, -1.10635, 0.8903]  # footprint radius 0.353 m
disable_collisions:
  - [arm_1_link, arm_2_link]  # adjacent
  - [arm_1_link, arm_3_link]  # never in collision in 10000 samples
  - [arm_1_link, arm_4_link]  # never in collision in 10000 samples
  - [arm_1_link, arm_5_link]  # never in collision in 10000 samples
  - [arm_1_link, arm_6_link]  # never in collision in 10000 samples
  - [arm_1_link, arm_tool_link]  # never in collision in 10000 samples
  - [arm_1_link, base_antenna_left_link]  # never in collision in 10000 samples
  - [arm_1_link, base_antenna_right_link]  # never in collision in 10000 samples
  - [arm_1_link, base_link]  # never in collision in 10000 samples
  - [arm_1_link, caster_back_left_2_link]  # never in collision in 10000 samples
  - [arm_1_link, caster_back_right_2_link]  # never in collision in 10000 samples
  - [arm_1_link, caster_front_left_2_link]  # never in collision in 10000 samples
  - [arm_1_link, caster_front_right_2_link]  # never in collision in 10000 samples
  - [arm_1_link, head_1_link]  # never in collision in 10000 samples
  - [arm_1_link, head_2_link]  # never in collision in 10000 samples
  - [arm_1_link, torso_fixed_column_link]  # in collision at the default posture
  - [arm_1_link, torso_fixed_link]  # never in collision in 10000 samples
  - [arm_1_link, torso_lift_link]  # adjacent
  - [arm_1_link, wheel_left_link]  # never in collision in 10000 samples
  - [arm_1_link, wheel_right_link]  # never in collision in 10000 samples
  - [arm_1_link, wrist_ft_link]  # never in collision in 10000 samples
  - [arm_1_link, wrist_ft_tool_link]  # never in collision in 10000 samples
  - [arm_2_link, arm_3_link]  # adjacent
  - [arm_2_link, arm_4_link]  # never in collision in 10000 samples
  - [arm_2_link, arm_5_link]  # never in collision in 10000 samples
  - [arm_2_link, arm_6_link]  # never in collision in 10000 samples
  - [arm_2_link, arm_tool_link]  # never in collision in 10000 samples
  - [arm_2_link, base_antenna_left_link]  # never in collision in 10000 samples
  - [arm_2_link, base_antenna_right_link]  # never in collision in 10000 samples
  - [arm_2_link, base_link]  # never in collision in 10000 samples
  - [arm_2_link, caster_back_left_2_link]  # never in collision in 10000 samples
  - [arm_2_link, caster_back_right_2_link]  # never in collision in 10000 samples
  - [arm_2_link, caster_front_left_2_link]  # never in collision in 10000 samples
  - [arm_2_link, caster_front_right_2_link]  # never in collision in 10000 samples
  - [arm_2_link, head_1_link]  # never in collision in 10000 samples
  - [arm_2_link, head_2_link]  # never in collision in 10000 samples
  - [arm_2_link, torso_fixed_column_link]  # never in collision in 10000 samples
  - [arm_2_link, torso_fixed_link]  # never in collision in 10000 samples
  - [arm_2_link, torso_lift_link]  # never in collision in 10000 samples
  - [arm_2_link, wheel_left_link]  # never in collision in 10000 samples
  - [arm_2_link, wheel_right_link]  # never in collision in 10000 samples
  - [arm_2_link, wrist_ft_link]  # never in collision in 10000 samples
  - [arm_2_link, wrist_ft_tool_link]  # never in collision in 10000 samples
  - [arm_3_link, arm_4_link]  # adjacent
  - [arm_3_link, arm_5_link]  # never in collision in 10000 samples
  - [arm_3_link, arm_6_link]  # never in collision in 10000 samples
  - [arm_3_link, arm_tool_link]  # never in collision in 10000 samples
  - [arm_3_link, base_antenna_left_link]  # never in collision in 10000 samples
  - [arm_3_link, base_antenna_right_link]  # never in collision in 10000 samples
  - [arm_3_link, base_link]  # never in collision in 10000 samples
  - [arm_3_link, caster_back_left_2_link]  # never in collision in 10000 samples
  - [arm_3_link, caster_back_right_2_link]  # never in collision in 10000 samples
  - [arm_3_link, caster_front_left_2_link]  # never in collision in 10000 samples
  - [arm_3_link, caster_front_right_2_link]  # never in collision in 10000 samples
  - [arm_3_link, head_1_link]  # never in collision in 10000 samples
  - [arm_3_link, head_2_link]  # never in collision in 10000 samples
  - [arm_3_link, wheel_left_link]  # never in collision in 10000 samples
  - [arm_3_link, wheel_right_link]  # never in collision in 10000 samples
  - [arm_3_link, wrist_ft_link]  # never in collision in 10000 samples
  - [arm_3_link, wrist_ft_tool_link]  # never in collision in 10000 samples
  - [arm_4_link, arm_5_link]  # adjacent
  - [arm_4_link, arm_6_link]  # never in collision in 10000 samples
  - [arm_4_link, arm_tool_link]  # never in collision in 10000 samples
  - [arm_4_link, base_antenna_left_link]  # never in collision in 10000 samples
  - [arm_4_link, base_antenna_right_link]  # never in collision in 10000 samples
  - [arm_4_link, caster_back_left_2_link]  # never in collision in 10000 samples
  - [arm_4_link, caster_back_right_2_link]  # never in collision in 10000 samples
  - [arm_4_link, caster_front_left_2_link]  # never in collision in 10000 samples
  - [arm_4_link, caster_front_right_2_link]  # never in collision in 10000 samples
  - [arm_4_link, wheel_left_link]  # never in collision in 10000 samples
  - [arm_4_link, wheel_right_link]  # never in collision in 10000 samples
  - [arm_4_link, wrist_ft_link]  # never in collision in 10000 samples
  - [arm_4_link, wrist_ft_tool_link]  # never in collision in 10000 samples
  - [arm_5_link, arm_6_link]  # adjacent
  - [arm_5_link, arm_tool_link]  # never in collision in 10000 samples
  - [arm_5_link, base_antenna_left_link]  # never in collision in 10000 samples
  - [arm_5_link, caster_back_left_2_link]  # never in collision in 10000 samples
  - [arm_5_link, caster_back_right_2_link]  # never in collision in 10000 samples
  - [arm_5_link, wrist_ft_link]  # never in collision in 10000 samples
  - [arm_5_link, wrist_ft_tool_link]  # never in collision in 10000 samples
  - [arm_6_link, arm_tool_link]  # adjacent
  - [arm_6_link, base_antenna_left_link]  # never in collision in 10000 samples
  - [arm_6_link, caster_back_left_2_link]  # never in collision in 10000 samples
  - [arm_6_link, caster_back_right_2_link]  # never in collision in 10000 samples
  - [arm_6_link, wrist_ft_link]  # in collision at the default posture
  - [arm_6_link, wrist_ft_tool_link]  # never in collision in 10000 samples
  - [arm_tool_link, base_antenna_left_link]  # never in collision in 10000 samples
  - [arm_tool_link, base_antenna_right_link]  # never in collision in 10000 samples
  - [arm_tool_link, caster_back_left_2_link]  # never in collision in 10000 samples
  - [arm_tool_link, caster_back_right_2_link]  # never in collision in 10000 samples
  - [arm_tool_link, caster_front_left_2_link]  # never in collision in 10000 samples
  - [arm_tool_link, wrist_ft_link]  # adjacent
  - [arm_tool_link, wrist_ft_tool_link]  # never in collision in 10000 samples
  - [base_antenna_left_link, base_antenna_right_link]  # never in collision in 10000 samples
  - [base_antenna_left_link, base_link]  # adjacent
  - [base_antenna_left_link, caster_back_left_2_link]  # never in collision in 10000 samples
  - [base_antenna_left_link, caster_back_right_2_link]  # never in collision in 10000 samples
  - [base_antenna_left_link, caster_front_left_2_link]  # never in collision in 10000 samples
  - [base_antenna_left_link, caster_front_right_2_link]  # never in collision in 10000 samples
  - [base_antenna_left_link, head_1_link]  # never in collision in 10000 samples
  - [base_antenna_left_link, head_2_link]  # never in collision in 10000 samples
  - [base_antenna_left_link, torso_fixed_column_link]  # never in collision in 10000 samples
  - [base_antenna_left_link, torso_fixed_link]  # never in collision in 10000 samples
  - [base_antenna_left_link, torso_lift_link]  # never in collision in 10000 samples
  - [base_antenna_left_link, wheel_left_link]  # never in collision in 10000 samples
  - [base_antenna_left_link, wheel_right_link]  # never in collision in 10000 samples
  - [base_antenna_left_link, wrist_ft_link]  # never in collision in 10000 samples
  - [base_antenna_left_link, wrist_ft_tool_link]  # never in collision in 10000 samples
  - [base_antenna_right_link, base_link]  # adjacent
  - [base_antenna_right_link, caster_back_left_2_link]  # never in collision in 10000 samples
  - [base_antenna_right_link, caster_back_right_2_link]  # never in collision in 10000 samples
  - [base_antenna_right_link, caster_front_left_2_link]  # never in collision in 10000 samples
  - [base_antenna_right_link, caster_front_right_2_link]  # never in collision in 10000 samples
  - [base_antenna_right_link, head_1_link]  # never in collision in 10000 samples
  - [base_antenna_right_link, head_2_link]  # never in collision in 10000 samples
  - [base_antenna_right_link, torso_fixed_column_link]  # never in collision in 10000 samples
  - [base_antenna_right_link, torso_fixed_link]  # never in collision in 10000 samples
  - [base_antenna_right_link, torso_lift_link]  # never in collision in 10000 samples
  - [base_antenna_right_link, wheel_left_link]  # never in collision in 10000 samples
  - [base_antenna_right_link, wheel_right_link]  # never in collision in 10000 samples
  - [base_antenna_right_link, wrist_ft_link]  # never in collision in 10000 samples
  - [base_link, caster_back_left_2_link]  # adjacent
  - [base_link, caster_back_right_2_link]  # adjacent
  - [base_link, caster_front_left_2_link]  # adjacent
  - [base_link, caster_front_right_2_link]  # adjacent
  - [base_link, head_1_link]  # never in collision in 10000 samples
  - [base_link, head_2_link]  # never in collision in 10000 samples
  - [base_link, torso_fixed_column_link]  # adjacent
  - [base_link, torso_fixed_link]  # adjacent
  - [base_link, torso_lift_link]  # never in collision in 10000 samples
  - [base_link, wheel_left_link]  # adjacent
  - [base_link, wheel_right_link]  # adjacent
  - [caster_back_left_2_link, caster_back_right_2_link]  # never in collision in 10000 samples
  - [caster_back_left_2_link, caster_front_left_2_link]  # never in collision in 10000 samples
  - [caster_back_left_2_link, caster_front_right_2_link]  # never in collision in 10000 samples
  - [caster_back_left_2_link, head_1_link]  # never in collision in 10000 samples
  - [caster_back_left_2_link, head_2_link]  # never in collision in 10000 samples
  - [caster_back_left_2_link, torso_fixed_column_link]  # never in collision in 10000 samples
  - [caster_back_left_2_link, torso_fixed_link]  # never in collision in 10000 samples
  - [caster_back_left_2_link, torso_lift_link]  # never in collision in 10000 samples
  - [caster_back_left_2_link, wheel_left_link]  # never in collision in 10000 samples
  - [caster_back_left_2_link, wheel_right_link]  # never in collision in 10000 samples
  - [caster_back_left_2_link, wrist_ft_link]  # never in collision in 10000 samples
  - [caster_back_left_2_link, wrist_ft_tool_link]  # never in collision in 10000 samples
  - [caster_back_right_2_link, caster_front_left_2_link]  # never in collision in 10000 samples
  - [caster_back_right_2_link, caster_front_right_2_link]  # never in collision in 10000 samples
  - [caster_back_right_2_link, head_1_link]  # never in collision in 10000 samples
  - [caster_back_right_2_link, head_2_link]  # never in collision in 10000 samples
  - [caster_back_right_2_link, torso_fixed_column_link]  # never in collision in 10000 samples
  - [caster_back_right_2_link, torso_fixed_link]  # never in collision in 10000 samples
  - [caster_back_right_2_link, torso_lift_link]  # never in collision in 10000 samples
  - [caster_back_right_2_link, wheel_left_link]  # never in collision in 10000 samples
  - [caster_back_right_2_link, wheel_right_link]  # never in collision in 10000 samples
  - [caster_back_right_2_link, wrist_ft_link]  # never in collision in 10000 samples
  - [caster_back_right_2_link, wrist_ft_tool_link]  # never in collision in 10000 samples
  - [caster_front_left_2_link, caster_front_right_2_link]  # never in collision in 10000 samples
  - [caster_front_left_2_link, head_1_link]  # never in collision in 10000 samples
  - [caster_front_left_2_link, head_2_link]  # never in collision in 10000 samples
  - [caster_front_left_2_link, torso_fixed_column_link]  # never in collision in 10000 samples
  - [caster_front_left_2_link, torso_fixed_link]  # never in collision in 10000 samples
  - [caster_front_left_2_link, torso_lift_link]  # never in collision in 10000 samples
  - [caster_front_left_2_link, wheel_left_link]  # never in collision in 10000 samples
  - [caster_front_left_2_link, wheel_right_link]  # never in collision in 10000 samples
  - [caster_front_right_2_link, head_1_link]  # never in collision in 10000 samples
  - [caster_front_right_2_link, head_2_link]  # never in collision in 10000 samples
  - [caster_front_right_2_link, torso_fixed_column_link]  # never in collision in 10000 samples
  - [caster_front_right_2_link, torso_fixed_link]  # never in collision in 10000 samples
  - [caster_front_right_2_link, torso_lift_link]  # never in collision in 10000 samples
  - [caster_front_right_2_link, wheel_left_link]  # never in collision in 10000 samples
  - [caster_front_right_2_link, wheel_right_link]  # never in collision in 10000 samples
  - [head_1_link, head_2_link]  # adjacent
  - [head_1_link, torso_fixed_column_link]  # never in collision in 10000 samples
  - [head_1_link, torso_fixed_link]  # never in collision in 10000 samples
  - [head_1_link, torso_lift_link]  # adjacent
  - [head_1_link, wheel_left_link]  # never in collision in 10000 samples
  - [head_1_link, wheel_right_link]  # never in collision in 10000 samples
  - [head_2_link, torso_fixed_column_link]  # never in collision in 10000 samples
  - [head_2_link, torso_fixed_link]  # never in collision in 10000 samples
  - [head_2_link, torso_lift_link]  # never in collision in 10000 samples
  - [head_2_link, wheel_left_link]  # never in collision in 10000 samples
  - [head_2_link, wheel_right_link]  # never in collision in 10000 samples
  - [torso_fixed_column_link, torso_fixed_link]  # in collision at the default posture
  - [torso_fixed_column_link, torso_lift_link]  # in collision at the default posture
  - [torso_fixed_column_link, wheel_left_link]  # never in collision in 10000 samples
  - [torso_fixed_column_link, wheel_right_link]  # never in collision in 10000 samples
  - [torso_fixed_link, torso_lift_link]  # adjacent
  - [torso_fixed_link, wheel_left_link]  # never in collision in 10000 samples
  - [torso_fixed_link, wheel_right_link]  # never in collision in 10000 samples
  - [torso_lift_link, wheel_left_link]  # never in collision in 10000 samples
  - [torso_lift_link, wheel_right_link]  # never in collision in 10000 samples
  - [wheel_left_link, wheel_right_link]  # never in collision in 10000 samples
  - [wrist_ft_link, wrist_ft_tool_link]  # adjacent
# Limits for timing paths into trajectories (hsplan plan writes `trajectory`). The arm's
# velocity limits are the URDF's (1.76-4.58 rad/s); the URDF has no acceleration limits. The
# base values are conservative choices below PAL's rated 1 m/s for the TIAGo base, not
# measured limits.
limits:
  base_linear_velocity: 0.5       # [m/s]
  base_linear_acceleration: 0.5   # [m/s^2]
  base_angular_velocity: 1.0      # [rad/s]
  base_angular_acceleration: 1.0  # [rad/s^2]
  arm_velocity_scale: 0.5         # half the URDF's joint velocity limits
  arm_acceleration: 2.0           # [rad/s^2]
