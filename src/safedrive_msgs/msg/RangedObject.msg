# A detection placed on the road plane, in the vehicle frame (REP 103: x forward, y left, z up)
# with its origin on the road below the middle of the front bumper.

uint8 STATUS_OK=0                # bottom edge touches the road inside the image
uint8 STATUS_ABOVE_HORIZON=1     # bottom edge at or above the horizon: no ground intersection
uint8 STATUS_CUT_OFF_BOTTOM=2    # road contact below the image's lowest visible road row:
                                 # distance from size cues (box height/width/top, track
                                 # history), never the contact row; see longitudinal_std_m
uint8 STATUS_BEYOND_MAX_RANGE=3  # ground point farther than the ranging node's max range
uint8 STATUS_INVALID_BOX=4       # NaN, infinite, degenerate or outside-the-image box
uint8 STATUS_TRUNCATED_SIDE=5    # box touches the image's left or right edge: width cue and
                                 # lateral refer to the visible part only

# Cues that contributed to longitudinal_m (bit mask in cues_used).
uint8 CUE_ROAD_CONTACT=1         # bottom edge on the road plane (the paper's method)
uint8 CUE_HEIGHT=2               # box height against the class height prior
uint8 CUE_WIDTH=4                # box width against the class width prior
uint8 CUE_TOP=8                  # box top row against the class height prior
uint8 CUE_TRACK=16               # the track's history (set by consumers, not by ranging)

Detection2D detection
uint8 status                     # STATUS_* above
float64 longitudinal_m           # [m] x of the object's near face where it meets the road
float64 lateral_m                # [m] y of the centre of that near face, positive to the left
geometry_msgs/Point left_ground_point   # [m] bottom-left box corner on the road (z = 0)
geometry_msgs/Point right_ground_point  # [m] bottom-right box corner on the road (z = 0)
float64 longitudinal_std_m       # [m] 1-sigma uncertainty of longitudinal_m (cues + status)
float64 lateral_std_m            # [m] 1-sigma uncertainty of lateral_m
float64 width_m                  # [m] object width estimate (box at its range, or class prior)
uint8 cues_used                  # CUE_* bit mask
