# Baxter from example-robot-data: one URDF with both arms, loaded through the
# same path as the two-UR5 cell. Its joint names already carry left_/right_.
# The robot's base link stands 0.93 m above the floor, as on its pedestal.
name: baxter
base_frame: world
backend: sim

models:
  baxter:
    urdf: package://example-robot-data/robots/baxter_description/urdf/baxter.urdf
    prefix: ""
    mount: {xyz: [0.0, 0.0, 0.93], rpy: [0.0, 0.0, 0.0]}

arms:
  left:
    model: baxter
    base_link: left_arm_mount
    flange_link: left_hand_link
    joints:
      left_s0: {position: [-1.70167, 1.70167], velocity: 1.0, acceleration: 2.0, jerk: 15.0}
      left_s1: {position: [-2.147, 1.047], velocity: 1.0, acceleration: 2.0, jerk: 15.0}
      left_e0: {position: [-3.0541, 3.0541], velocity: 1.0, acceleration: 2.0, jerk: 15.0}
      left_e1: {position: [-0.05, 2.618], velocity: 1.0, acceleration: 2.0, jerk: 15.0}
      left_w0: {position: [-3.059, 3.059], velocity: 2.0, acceleration: 4.0, jerk: 30.0}
      left_w1: {position: [-1.57079, 2.094], velocity: 2.0, acceleration: 4.0, jerk: 30.0}
      left_w2: {position: [-3.059, 3.059], velocity: 2.0, acceleration: 4.0, jerk: 30.0}
    home: [-0.08, -1.0, -1.19, 1.94, 0.67, 1.03, -0.5]
    gripper:
      # Our parallel gripper model in place of Baxter's electric gripper, same TCP.
      tcp_in_flange: {xyz: [0.0, 0.0, 0.158], rpy: [0.0, 0.0, 0.0]}
      max_opening_m: 0.08
      finger_length_m: 0.045
      body_size_m: [0.07, 0.12, 0.09]
  right:
    model: baxter
    base_link: right_arm_mount
    flange_link: right_hand_link
    joints:
      right_s0: {position: [-1.70167, 1.70167], velocity: 1.0, acceleration: 2.0, jerk: 15.0}
      right_s1: {position: [-2.147, 1.047], velocity: 1.0, acceleration: 2.0, jerk: 15.0}
      right_e0: {position: [-3.0541, 3.0541], velocity: 1.0, acceleration: 2.0, jerk: 15.0}
      right_e1: {position: [-0.05, 2.618], velocity: 1.0, acceleration: 2.0, jerk: 15.0}
      right_w0: {position: [-3.059, 3.059], velocity: 2.0, acceleration: 4.0, jerk: 30.0}
      right_w1: {position: [-1.57079, 2.094], velocity: 2.0, acceleration: 4.0, jerk: 30.0}
      right_w2: {position: [-3.059, 3.059], velocity: 2.0, acceleration: 4.0, jerk: 30.0}
    home: [0.08, -1.0, 1.19, 1.94, -0.67, 1.03, 0.5]
    gripper:
      # Our parallel gripper model in place of Baxter's electric gripper, same TCP.
      tcp_in_flange: {xyz: [0.0, 0.0, 0.158], rpy: [0.0, 0.0, 0.0]}
      max_opening_m: 0.08
      finger_length_m: 0.045
      body_size_m: [0.07, 0.12, 0.09]

camera:
  frame_id: camera_depth_optical_frame
  pose_in_base: {xyz: [2.3, 0.0, 1.1], rpy: [-1.5707963, 0.0, 1.5707963]}
  camera_info:
    image_width: 640
    image_height: 480
    camera_name: asus_xtion
    camera_matrix: {rows: 3, cols: 3, data: [570.3, 0.0, 319.5, 0.0, 570.3, 239.5, 0.0, 0.0, 1.0]}
    distortion_model: plumb_bob
    distortion_coefficients: {rows: 1, cols: 5, data: [0.0, 0.0, 0.0, 0.0, 0.0]}

hold:
  arm: left
  tcp_in_base: {xyz: [0.75, 0.1, 1.45], rpy: [0.0, 1.5707963, 0.0]}

table:
  # A low bench in front of the robot, below the hanging towel.
  height_m: 0.3
  x_range_m: [0.5, 1.1]
  y_range_m: [-0.6, 0.6]

safety:
  workspace:
    x_range_m: [-0.5, 1.6]
    y_range_m: [-1.4, 1.4]
    z_range_m: [0.35, 2.2]
