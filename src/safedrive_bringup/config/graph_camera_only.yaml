# The safedrive graph with the camera as the ONLY source of ego speed (no CAN bus, no IMU):
# safedrive-launch config/graph_camera_only.yaml. Same nodes as graph.yaml plus egomotion
# (visual ego speed from the road plane, safedrive_egomotion). Its twist goes out on
# /vehicle/twist_camera, and the tracker and danger read that topic instead of
# /vehicle/twist: whatever a bag or a vehicle publishes on /vehicle/twist (the sample bag's
# lidar-odometry speed) cannot reach the graph, and a recording keeps both for comparison.
# An invalid camera estimate publishes no twist: tracker and danger then run degraded.
variables:
  HAPTICS_PORT: /dev/ttyUSB0    # serial port of the haptic actuator (or the emulator's pty)
  EGO_TWIST: /vehicle/twist_camera

processes:
  - name: detect
    node: safedrive-detect
    params: safedrive_detect/config/params.yaml
  - name: egomotion
    node: safedrive-egomotion
    params: safedrive_egomotion/config/params.yaml
    remappings:
      vehicle/twist: ${EGO_TWIST}
  - name: ranging
    node: safedrive-ranging
    params: safedrive_ranging/config/params.yaml
  - name: tracker
    node: safedrive-tracker
    params: safedrive_tracker/config/params.yaml
    remappings:
      vehicle/twist: ${EGO_TWIST}
  - name: danger
    node: safedrive-danger
    params: safedrive_danger/config/params.yaml
    remappings:
      vehicle/twist: ${EGO_TWIST}
  - name: haptics
    node: safedrive-haptics
    params: safedrive_haptics/config/params.yaml
    parameters:
      port: ${HAPTICS_PORT}
