rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    safedrive.attribution: 'KITTI raw data, Geiger, Lenz, Stiller, Urtasun, "Vision
      meets Robotics: The KITTI Dataset", IJRR 2013; CC BY-NC-SA 3.0'
    safedrive.camera_height_m: '1.65'
    safedrive.camera_info: 'monocular: P = [K | 0], R = I (camera 2 offset in TF)'
    safedrive.camera_to_bumper_m: '1.65'
    safedrive.ego_speed_source: 'lidar: velodyne scan-to-scan ICP (derived, not measured)'
    safedrive.frames: '78'
    safedrive.ground_truth: none (the drive has no tracklet_labels.xml)
    safedrive.image_encoding: jpeg quality 90
    safedrive.missing_images: none
    safedrive.source: 2011_09_26_drive_0052_sync
    safedrive.stamps: 'nominal: frame * 0.1035 s from the drive date 00:00 UTC (the
      drive has no image_02/timestamps.txt)'
    safedrive.tf_static: 'base_link -> camera_optical_frame: camera mount -> velodyne:
      calib_velo_to_cam, R_rect_00, P_rect_02 offset -> imu -> gps: calib_imu_to_velo,
      identity'
    safedrive.vehicle_frame: 'base_link: REP 103, origin on the road below the middle
      of the front bumper'
  duration:
    nanoseconds: 7969500000
  files:
  - duration:
      nanoseconds: 7969500000
    message_count: 235
    path: kitti_2011_09_26_drive_0052.mcap
    starting_time:
      nanoseconds_since_epoch: 1316995200000000000
  message_count: 235
  relative_file_paths:
  - kitti_2011_09_26_drive_0052.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1316995200000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 1
    topic_metadata:
      name: /tf_static
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 4294967295
          sec: 2147483647
        depth: 1
        durability: transient_local
        history: keep_last
        lifespan:
          nsec: 4294967295
          sec: 2147483647
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 4294967295
          sec: 2147483647
        reliability: reliable
      serialization_format: cdr
      type: tf2_msgs/msg/TFMessage
      type_description_hash: 
        RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087
  - message_count: 78
    topic_metadata:
      name: /camera/image_raw/compressed
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 4294967295
          sec: 2147483647
        depth: 1
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 4294967295
          sec: 2147483647
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 4294967295
          sec: 2147483647
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/CompressedImage
      type_description_hash: 
        RIHS01_15640771531571185e2efc8a100baf923961a4d15d5569652e6cb6691e8e371a
  - message_count: 78
    topic_metadata:
      name: /camera/camera_info
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 4294967295
          sec: 2147483647
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 4294967295
          sec: 2147483647
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 4294967295
          sec: 2147483647
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/CameraInfo
      type_description_hash: 
        RIHS01_b3dfd68ff46c9d56c80fd3bd4ed22c7a4ddce8c8348f2f59c299e73118e7e275
  - message_count: 78
    topic_metadata:
      name: /vehicle/twist
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 4294967295
          sec: 2147483647
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 4294967295
          sec: 2147483647
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 4294967295
          sec: 2147483647
        reliability: reliable
      serialization_format: cdr
      type: geometry_msgs/msg/TwistStamped
      type_description_hash: 
        RIHS01_5f0fcd4f81d5d06ad9b4c4c63e3ea51b82d6ae4d0558f1d475229b1121db6f64
  version: 9
