# The safedrive graph with the camera as the ONLY source of ego speed (no CAN bus, no IMU):
# safedrive-launch config/graph_camera_only.yaml. The nodes of graph.yaml plus egomotion
# (visual ego speed from the road plane, safedrive_egomotion). Its twist goes out on
# /vehicle/twist_camera, and the tracker and danger read that topic instead of
# /vehicle/twist: whatever a bag or a vehicle publishes on /vehicle/twist (the sample bag's
# lidar-odometry speed) cannot reach the graph. An invalid camera estimate publishes no
# twist: tracker and danger then run degraded (no ego speed).
# respawn (ROS launch's convention): a node that dies is started again after respawn_delay
# seconds; meanwhile the haptic device shows the fault pattern (its input is stale).
variables:
  HAPTICS_PORT: /dev/ttyUSB0    # serial port of the haptic actuator (or the emulator's pty)
  EGO_TWIST: /vehicle/twist_camera

processes:
  - name: detect
    node: safedrive-detect
    params: safedrive_detect/config/params.yaml
    respawn: true
    respawn_delay: 1.0
  - name: egomotion
    node: safedrive-egomotion
    params: safedrive_egomotion/config/params.yaml
    respawn: true
    respawn_delay: 1.0
    remappings:
      vehicle/twist: ${EGO_TWIST}
  - name: ranging
    node: safedrive-ranging
    params: safedrive_ranging/config/params.yaml
    respawn: true
    respawn_delay: 1.0
  - name: tracker
    node: safedrive-tracker
    params: safedrive_tracker/config/params.yaml
    respawn: true
    respawn_delay: 1.0
    remappings:
      vehicle/twist: ${EGO_TWIST}
  - name: danger
    node: safedrive-danger
    params: safedrive_danger/config/params.yaml
    respawn: true
    respawn_delay: 1.0
    remappings:
      vehicle/twist: ${EGO_TWIST}
  - name: haptics
    node: safedrive-haptics
    params: safedrive_haptics/config/params.yaml
    respawn: true
    respawn_delay: 1.0
    parameters:
      port: ${HAPTICS_PORT}
  - name: viz                  # image overlays, 3D markers, camera TF (Foxglove, RViz)
    node: safedrive-viz
    params: safedrive_viz/config/params.yaml
    respawn: true              # a display crash must not stop the safety chain
    respawn_delay: 1.0
    nice: 10                   # nor may a display take CPU from it
