# Danger evaluation of one tracked object.

uint8 ZONE_DANGER=0      # |lateral| < 2 m: in the ego path
uint8 ZONE_ATTENTION=1   # 2 m <= |lateral| < 5 m
uint8 ZONE_SAFE=2        # 5 m <= |lateral| < 10 m
uint8 ZONE_IGNORED=3     # |lateral| >= 10 m or untrustworthy range

uint8 CRITERION_NONE=0
uint8 CRITERION_STOPPING_DISTANCE=1   # paper: stopping distance vs longitudinal distance
uint8 CRITERION_TIME_TO_COLLISION=2   # default: TTC and required deceleration
uint8 CRITERION_INTERSECTION=3        # lateral crossing time vs arrival time
uint8 CRITERION_DISTANCE=4            # Euclidean distance only

uint32 track_id
string class_name        # KITTI class name
uint8 zone               # ZONE_* above
uint8 criterion          # CRITERION_* above
float64 danger           # D in [0, 10]
uint8 haptic_level       # level this object alone would ask for (Danger.LEVEL_*)
float64 longitudinal_m   # [m] as tracked
float64 lateral_m        # [m] as tracked
float64 ttc_s            # [s] time to collision; +inf when not closing in
bool in_path             # the predicted paths of object and ego car overlap within the horizon
float64 lateral_clearance_m   # [m] smallest predicted gap between the object's and the ego
                              # car's sides within the horizon; negative: they overlap
float64 closing_speed_mps     # [m/s] positive when the gap shrinks
float64 closing_speed_std_mps # [m/s] 1-sigma of closing_speed_mps
float64 acceleration_longitudinal_mps2  # [m/s^2] object's estimated relative acceleration
float64 time_to_impact_s      # [s] with the estimated acceleration; +inf when none predicted
