# safedrive-tracker parameters (defaults of safedrive_tracker.core.TrackerConfig plus the
# node's own; test_node.py checks they agree). Sources of the defaults: README.md.
/**:                             # every node name and namespace (-r __ns:=, -r __node:=)
  ros__parameters:
    method: 'kalman'
    max_missed_frames: 0
    max_time_gap_s: 1.0
    reported_std_scale: 1.0
    longitudinal_std_per_m2: 0.001
    longitudinal_std_fraction: 0.025
    longitudinal_std_min_m: 0.3
    lateral_std_near_m: 0.1
    lateral_std_far_m: 0.2
    euclidean_longitudinal_gate_m: 6.0
    euclidean_lateral_gate_m: 1.0
    confirmation_updates: 2
    confirmation_time_s: 0.05
    max_coast_s: 0.6
    tentative_max_coast_s: 0.15
    max_range_m: 80.0
    gate_chi2: 13.82
    second_chance_gate_chi2: 40.0
    face_change_cost: 2.0
    acceleration_std_longitudinal_mps2: 5.0
    acceleration_std_lateral_mps2: 2.0
    yaw_acceleration_std_radps2: 0.3
    initial_velocity_std_longitudinal_mps: 20.0
    initial_velocity_std_lateral_mps: 7.5
    consistency_window_updates: 5
    max_ego_speed_mps: 70.0
    max_objects_per_message: 200
    duplicate_width_fraction: 0.25
    max_ego_speed_age_s: 0.5
    frame_id: 'base_link'
    use_camera_info: true
    camera_to_bumper_m: 1.65
    camera_lateral_offset_m: 0.0
