# Emergency brake assist request from the haptics node: a state, not an edge. Published
# reliable + transient local (a late subscriber gets the current state at once), on every
# change and again at a fixed rate, so a consumer can detect a dead publisher (deadline QoS;
# see the haptics README). Withdrawn (active=false) on every exit path of the node.
std_msgs/Header header   # stamp of the /danger frame that caused it
bool active              # true: brake requested; false: request withdrawn
uint32 track_id          # most dangerous track
float64 danger           # its D (>= 10 while active)
