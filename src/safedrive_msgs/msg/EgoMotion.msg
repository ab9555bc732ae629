# Ego motion estimated from the camera alone (safedrive_egomotion), for one camera frame.
# The forward speed is also published as geometry_msgs/TwistStamped on vehicle/twist.

std_msgs/Header header      # stamp copied from the newer of the two images; frame_id base_link
bool valid                  # false: too little road texture or evidence; do not use speed
string invalid_reason       # why valid is false; empty when valid
bool standstill             # true when the car is judged stopped (speed set to 0)
float64 speed_mps           # [m/s] forward speed over ground, positive forward
float64 speed_std_mps       # [m/s] 1-sigma
float64 yaw_rate_radps      # [rad/s] positive turning left (REP 103)
float64 yaw_rate_std_radps  # [rad/s] 1-sigma
float64 camera_pitch_rad    # [rad] camera pitch to the road, positive looking down
float64 camera_pitch_std_rad  # [rad] 1-sigma
uint32 inliers              # road features or pixels that supported the estimate
