# The safedrive graph: five nodes, each its own process (safedrive-launch config/graph.yaml).
# Parameters come from each package's config/params.yaml; override with `parameters:` here
# or remap topics with `remappings:`. Variables: --var NAME=VALUE on the command line.
# respawn (ROS launch's convention): a node that dies is started again after respawn_delay
# seconds; meanwhile the haptic device shows the fault pattern (its input is stale).
variables:
  HAPTICS_PORT: /dev/ttyUSB0    # serial port of the haptic actuator (or the emulator's pty)

processes:
  - name: detect
    node: safedrive-detect
    params: safedrive_detect/config/params.yaml
    respawn: true
    respawn_delay: 1.0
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
  - name: danger
    node: safedrive-danger
    params: safedrive_danger/config/params.yaml
    respawn: true
    respawn_delay: 1.0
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
