/**:                             # every node name and namespace (-r __ns:=, -r __node:=)
  ros__parameters:
    camera_height_m: 1.65          # camera above the road [m]: the metric scale (KITTI)
    camera_height_std_m: 0.03      # its uncertainty (load, tyres) [m]
    camera_pitch_rad: 0.0          # calibrated pitch to the road (KITTI: level), the prior
    camera_pitch_std_rad: 0.0087   # body pitch around it (braking, load): 0.5 degree
    pitch_change_std_rad: 0.005    # pitch change between two frames (bumps)
    camera_roll_rad: 0.0           # calibrated roll to the road, the prior
    camera_roll_std_rad: 0.02      # road cross-slope (2.5 %) and body roll: ~1 degree
    downscale_levels: 1            # image halved once: 621x188 for KITTI
    road_max_distance_m: 30.0      # road features between these distances [m]
    road_min_distance_m: 3.0
    road_half_width_m: 8.0         # ... and within this lateral distance [m]
    box_margin_px: 8.0             # detection boxes masked out with this margin [px]
    max_features: 300
    feature_quality: 0.001         # Shi-Tomasi, relative (min_texture is the floor)
    min_feature_distance_px: 6     # [processed px]
    min_texture: 0.001             # Lucas-Kanade minEigThreshold (flat corners dropped)
    lk_window_px: 21               # [processed px]
    lk_levels: 3
    max_forward_backward_px: 0.3   # forward-backward tracking check [processed px]
    noise_px: 0.3                  # tracking noise, 1 sigma [processed px]
    min_inliers: 25                # road features that must fit one road-plane motion
    min_inlier_fraction: 0.4
    max_speed_std_mps: 1.0         # more uncertain: invalid [m/s]
    standstill_flow_px: 0.15       # median road flow below this: standstill [camera px]
    max_dt_s: 0.5                  # no estimate across a larger image gap [s]
    max_speed_mps: 70.0
    max_acceleration_mps2: 10.0    # speed jumps beyond 1 g (+3 sigma): invalid
    reversal_min_speed_mps: 0.3    # forward <-> reverse only through a standstill
    direction_memory_s: 2.0
    frame_id: base_link
    use_detections: true           # mask the detections' boxes (moving road users)
    detections_max_age_s: 0.5
