# All ranged objects of one camera frame.

# Where camera_pitch_rad came from.
uint8 PITCH_CALIBRATED=0   # the configured mount pitch (too little evidence in this frame)
uint8 PITCH_ESTIMATED=1    # estimated from this frame's objects (and smoothed over time)

std_msgs/Header header     # stamp copied from the detections (and so from the image);
                           # frame_id: the vehicle frame the positions are in (base_link)
float64 camera_pitch_rad      # [rad] camera pitch to the road used for this frame,
                              # positive when the camera looks down at the road
float64 camera_pitch_std_rad  # [rad] 1-sigma of camera_pitch_rad
uint8 pitch_source            # PITCH_* above
RangedObject[] objects
