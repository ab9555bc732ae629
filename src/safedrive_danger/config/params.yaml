# safedrive-danger parameters: the defaults of safedrive_danger.config
# (regenerate: python -m safedrive_danger.config > config/params.yaml).
# Descriptions and sources: README.md.
/**:
  ros__parameters:
    profile: 'default'
    danger_zone_half_width_m: 2.0
    attention_zone_half_width_m: 5.0
    safe_zone_half_width_m: 10.0
    zone_coefficient_danger: 1.0
    zone_coefficient_attention: 0.8
    zone_coefficient_safe: 0.5
    unknown_class_vulnerability: 1.0
    reaction_time_s: 1.0
    friction_coefficient: 0.8
    gravity_mps2: 9.81
    stopping_margin_m: 10.0
    attention_distance_range_m: [0.0, 50.0]
    safe_distance_range_m: [5.0, 50.0]
    crossing_horizon_s: 3.0
    crossing_tolerance_s: 1.0
    paper_inclusive_zone_edges: true
    paper_round_danger: true
    paper_max_longitudinal_m: 50.0
    use_tentative_tracks: false
    ttc_levels_s: [3.0, 2.2, 1.6, 1.0]
    ttc_no_danger_s: 6.0
    warning_deceleration_levels_mps2: [3.4, 5.0, 6.5]
    deceleration_no_danger_mps2: 1.0
    time_min_deceleration_mps2: 1.0
    eba_deceleration_mps2: 6.0
    brake_latency_s: 0.3
    significance_sigma: 1.0
    level_confidence_sigma: [0.0, 1.5, 1.75, 2.0]
    acceleration_window_s: 1.0
    range_fit_window_s: 1.5
    onset_window_s: 3.0
    onset_sigma: 3.5
    range_fit_min_noise_share: 0.5
    acceleration_noise_floor_mps2: 0.2
    acceleration_limit_mps2: 10.0
    ego_width_m: 1.82
    unknown_class_width_m: 1.8
    min_closing_speed_mps: 1.0
    standstill_speed_mps: 0.5
    close_pass_clearance_m: 1.5
    max_velocity_std_mps: 5.0
    headway_warning_s: 1.0
    headway_min_speed_mps: 8.33
    crossing_min_lateral_speed_mps: 0.5
    crossing_significance_sigma: 3.0
    crossing_min_track_age_frames: 10
    crossing_persistence_frames: 3
    proximity_max_danger: 6.0
    min_on_time_s: 0.5
    hysteresis_danger: 0.5
    vulnerability:
      Car: 1.0
      Van: 1.0
      Truck: 0.8
      Tram: 0.9
      Misc: 1.0
      Pedestrian: 1.5
      Cyclist: 1.5
    class_width_m:
      Car: 1.8
      Van: 2.0
      Truck: 2.5
      Tram: 2.6
      Misc: 1.0
      Pedestrian: 0.6
      Cyclist: 0.8
    max_ego_speed_age_s: 0.5
    max_ego_speed_mps: 70.0
    max_tracks_delay_s: 1.0
    node_clock_check: 'strict'
    replay_clock_offset_s: 86400.0
    frame_id: 'base_link'
    tracks_timeout_s: 0.5
    fallback_ego_speed_mps: -1.0
