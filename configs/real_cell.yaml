# A real cell: two UR5e arms (RTDE), each with a Robotiq 2F-85 on its URCap, and an
# Intel RealSense D435-class depth camera, laid out like configs/robot.yaml.
# Addresses, the camera's serial and its pose (your hand-eye result) are this
# cell's: replace them with yours. Validate without hardware (it says which
# driver extras are missing):  unfold-towel --config configs/real_cell.yaml --check
# Bring-up, moving nothing:   unfold-towel --config configs/real_cell.yaml --check --connect
# Frames: `world` is on the floor below the middle of the stand, x towards the
# camera, y to the left arm, z up (REP-103). Units SI.
name: dual-ur5e
base_frame: world
backend: real

models:
  left:
    urdf: urdf/ur5e.urdf
    prefix: left_
    mount: {xyz: [0.0, 0.4, 1.0], rpy: [0.0, 0.0, 0.0]}
  right:
    urdf: urdf/ur5e.urdf
    prefix: right_
    mount: {xyz: [0.0, -0.4, 1.0], rpy: [0.0, 0.0, 0.0]}

arms:
  left:
    model: left
    base_link: left_base_link
    flange_link: left_tool0
    # From base to flange. Velocity, acceleration and jerk are the cell's
    # working limits, well inside the UR5e's rated 3.14 rad/s.
    joints:
      left_shoulder_pan_joint:  {position: [-3.14159, 3.14159], velocity: 1.2, acceleration: 3.0, jerk: 20.0}
      left_shoulder_lift_joint: {position: [-3.14159, 1.0],     velocity: 1.2, acceleration: 3.0, jerk: 20.0}
      left_elbow_joint:         {position: [-3.0, 3.0],         velocity: 1.5, acceleration: 3.0, jerk: 20.0}
      left_wrist_1_joint:       {position: [-6.28318, 6.28318], velocity: 2.0, acceleration: 4.0, jerk: 30.0}
      left_wrist_2_joint:       {position: [-6.28318, 6.28318], velocity: 2.0, acceleration: 4.0, jerk: 30.0}
      left_wrist_3_joint:       {position: [-6.28318, 6.28318], velocity: 2.0, acceleration: 4.0, jerk: 30.0}
    home: [0.0, -1.9, 1.9, -1.57, -1.57, 0.0]
    gripper:
      # A Robotiq 2F-85-class gripper: the TCP sits between the fingertip pads.
      tcp_in_flange: {xyz: [0.0, 0.0, 0.16], rpy: [0.0, 0.0, 0.0]}
      max_opening_m: 0.085
      finger_length_m: 0.045
      body_size_m: [0.08, 0.14, 0.11]
      # Closed on cloth, a wider finger gap than this holds more than one layer. Measure
      # it on the cell's towels: close on one layer and on two, and take the middle.
      one_layer_gap_m: 0.0035
  right:
    model: right
    base_link: right_base_link
    flange_link: right_tool0
    joints:
      right_shoulder_pan_joint:  {position: [-3.14159, 3.14159], velocity: 1.2, acceleration: 3.0, jerk: 20.0}
      right_shoulder_lift_joint: {position: [-3.14159, 1.0],     velocity: 1.2, acceleration: 3.0, jerk: 20.0}
      right_elbow_joint:         {position: [-3.0, 3.0],         velocity: 1.5, acceleration: 3.0, jerk: 20.0}
      right_wrist_1_joint:       {position: [-6.28318, 6.28318], velocity: 2.0, acceleration: 4.0, jerk: 30.0}
      right_wrist_2_joint:       {position: [-6.28318, 6.28318], velocity: 2.0, acceleration: 4.0, jerk: 30.0}
      right_wrist_3_joint:       {position: [-6.28318, 6.28318], velocity: 2.0, acceleration: 4.0, jerk: 30.0}
    home: [0.0, -1.9, 1.9, -1.57, -1.57, 0.0]
    gripper:
      tcp_in_flange: {xyz: [0.0, 0.0, 0.16], rpy: [0.0, 0.0, 0.0]}
      max_opening_m: 0.085
      finger_length_m: 0.045
      body_size_m: [0.08, 0.14, 0.11]
      one_layer_gap_m: 0.0035

camera:
  frame_id: camera_depth_optical_frame
  # Optical frame (x right, y down, z forward) 2.1 m in front of the stand,
  # level, looking back at the towel (-x in world).
  pose_in_base: {xyz: [2.1, 0.0, 1.0], rpy: [-1.5707963, 0.0, 1.5707963]}
  # Nominal D435 depth intrinsics at 640x480; each frame carries the device's own.
  camera_info:
    image_width: 640
    image_height: 480
    camera_name: realsense_d435
    camera_matrix: {rows: 3, cols: 3, data: [385.0, 0.0, 319.5, 0.0, 385.0, 239.5, 0.0, 0.0, 1.0]}
    distortion_model: plumb_bob
    distortion_coefficients: {rows: 1, cols: 5, data: [0.0, 0.0, 0.0, 0.0, 0.0]}
    rectification_matrix: {rows: 3, cols: 3, data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]}
    projection_matrix: {rows: 3, cols: 4, data: [385.0, 0.0, 319.5, 0.0, 0.0, 385.0, 239.5, 0.0, 0.0, 0.0, 1.0, 0.0]}

hold:
  # Gripper A presents the towel 0.55 m in front of the stand, pointing down
  # with its fingers closing along x (across the towel's plane, which faces
  # the camera). The holding arm then stays above the towel, out of the free
  # arm's way, and the towel hangs far enough from the stand for the free
  # gripper to approach it from behind.
  arm: left
  tcp_in_base: {xyz: [0.55, 0.0, 1.40], rpy: [3.1415927, 0.0, 1.5707963]}

table:
  # The stand's top, on which both arms are mounted near its front edge, so
  # that they can reach down in front of it.
  height_m: 1.0
  x_range_m: [-0.45, 0.08]
  y_range_m: [-0.75, 0.75]

planning:
  min_arm_distance_m: 0.04
  min_table_distance_m: 0.02
  approach_distance_m: 0.12
  pregrasp_distance_m: 0.04
  retreat_distance_m: 0.10

safety:
  # Every TCP stays in this box on every trajectory: in front of the stand's
  # back, between the camera and the stand, above the floor.
  workspace:
    x_range_m: [-0.3, 1.3]
    y_range_m: [-1.0, 1.0]
    z_range_m: [0.3, 2.0]

devices:
  # One controller per arm (RTDE on 30004; the pendant in remote control).
  arms:
    left:  {host: 192.168.1.101, frequency_hz: 500.0, lookahead_s: 0.1, gain: 300.0}
    right: {host: 192.168.1.102, frequency_hz: 500.0, lookahead_s: 0.1, gain: 300.0}
  # The Robotiq URCap's socket on each arm's controller. The finger gap is read from
  # POS: stroke_m (0.085) at 0, none at touching_count (230; close on nothing, read POS).
  grippers:
    left:  {host: 192.168.1.101, port: 63352, speed: 255, force: 100}
    right: {host: 192.168.1.102, port: 63352, speed: 255, force: 100}
  camera: {driver: realsense, serial: "123456789012", width: 640, height: 480, fps: 30}
