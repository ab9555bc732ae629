# One tracked object on the road plane, vehicle frame (REP 103), origin at the front bumper.

uint8 STATE_TENTATIVE=0  # seen too few times to be trusted
uint8 STATE_CONFIRMED=1  # updated by a detection in this frame
uint8 STATE_COASTING=2   # confirmed before, predicted only in this frame (missed)

uint32 id                # stable over the track's life; never reused while the node runs
string class_name        # KITTI class name (see Detection2D)
uint8 state              # STATE_* above
float64 longitudinal_m   # [m] filtered x position
float64 lateral_m        # [m] filtered y position, positive to the left
float64 velocity_longitudinal_mps  # [m/s] relative velocity dx/dt; negative = closing in
float64 velocity_lateral_mps       # [m/s] relative velocity dy/dt; positive = moving left
float64 position_std_m             # [m] 1-sigma position uncertainty (largest axis)
float64 longitudinal_std_m         # [m] 1-sigma of longitudinal_m
float64 lateral_std_m              # [m] 1-sigma of lateral_m
float64 velocity_longitudinal_std_mps  # [m/s] 1-sigma
float64 velocity_lateral_std_mps       # [m/s] 1-sigma
bool absolute_velocity_valid       # true when ego speed was known and compensated
float64 absolute_velocity_longitudinal_mps  # [m/s] over ground, ego-compensated
float64 absolute_velocity_lateral_mps       # [m/s] over ground, ego-compensated
# Covariance of the state [longitudinal_m, lateral_m, velocity_longitudinal_mps,
# velocity_lateral_mps], row-major 4x4, in m^2, m^2/s and m^2/s^2.
float64[16] covariance
float64 length_m         # [m] object length used (class prior or estimate)
float64 width_m          # [m] object width used (class prior or estimate)
uint32 age_frames        # frames since the track was born
uint32 missed_frames     # consecutive frames without a matched detection
RangedObject last_measurement  # the detection that last updated the track (box, status)
