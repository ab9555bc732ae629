# Danger of one camera frame: what other ADAS nodes subscribe to on /danger.

# Haptic levels (paper Table 3): D in [7,8) 1, [8,9) 2, [9,10) 3, D >= 10 emergency brake.
uint8 LEVEL_NONE=0
uint8 LEVEL_1=1
uint8 LEVEL_2=2
uint8 LEVEL_3=3
uint8 LEVEL_EBA=4        # emergency brake assist request

std_msgs/Header header   # copied from the tracks (and so from the image)
bool valid               # false when inputs were stale; then do not read "no danger" from it
string invalid_reason    # why valid is false; empty when valid
string profile           # danger profile used: "paper" or "default"
bool ego_speed_valid     # false: no recent plausible ego speed; criteria that need it skipped
float64 ego_speed_mps    # [m/s] ego speed used for this frame (0 when ego_speed_valid false)
string[] skipped_criteria  # criteria not evaluated this frame, each "name: reason"
                           # (e.g. "stopping_distance: no ego speed"); empty when none
float64 max_danger       # max D over objects, 0 when none
uint32 max_danger_track_id   # track id of the most dangerous object (0 when none)
uint8 haptic_level       # LEVEL_* above for the frame, after hysteresis
DangerObject[] objects
