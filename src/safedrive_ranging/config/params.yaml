/**:                             # every node name and namespace (-r __ns:=, -r __node:=)
  ros__parameters:
    method: fused                  # fused (road plane + size cues) | road_plane (paper)
    camera_height_m: 1.65          # KITTI cameras above the road
    camera_to_bumper_m: 1.65       # not published by KITTI; = safedrive_bag_tools' value
    camera_lateral_offset_m: 0.0   # the camera (KITTI cam 2) on the centre line
    camera_pitch_rad: 0.0          # KITTI cameras are mounted level with the ground plane
    camera_roll_rad: 0.0
    box_bottom: near_face          # visible: boxes end at the wheels (detector at 832x256)
    max_range_m: 80.0
    cut_off_margin_px: 12.0        # detector boxes stop 3-10 px above the image bottom
    side_margin_px: 2.0
    road_height_std_m: 0.05        # fused only: road under a near object vs the plane
    road_grade_std_rad: 0.008      #   horizon spread of a frame when not estimated (6 px)
    row_std_px: 8.0                #   contact row vs the frame's horizon (within-frame std)
    box_edge_std_px: 2.0           #   pixel noise of a box edge (size cues)
    robust_scale: 2.5
    class_switch_penalty: 6.0
    sigma_scale: 0.8               # sigma calibration (README)
    cut_off_sigma_factor: 0.7      #   ... times this for bottom-cut boxes
    truncated_sigma_factor: 1.0    #   ... and this for side-truncated ones,
    truncated_length_share: 0.3    #   plus this share of the class length
    far_sigma_factor: 0.8          #   ... and this at 50 m (1 up to 25 m)
    longitudinal_std_floor_m: 0.15
    lateral_std_floor_m: 0.15
    estimate_pitch: true
    pitch_correlation_s: 1.0
    frame_id: base_link
