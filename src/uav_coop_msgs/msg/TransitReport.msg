# What a UAV radios at transit step k (topic /uavN/transit_out; the world delivers a copy
# inside each teammate's and the ground station's RadioDelivery only when the channel
# model lets it through). A receiver finds gaps and duplicates by seq.
std_msgs/Header header      # stamp: simulated time of step k
uint16 sender               # UAV id
uint32 seq                  # = step: one report per step
uint32 step                 # k
float64 x                   # cells, 1-based, continuous: the sender's pose at the start of step k
float64 y
float64 heading_rad         # counter-clockwise from +x
bool arrived                # within the arrival radius of its goal: it flies no more
Threat[<=1] threat          # the pop-up threat the sender knows of, if any
uint8[16] auth_tag          # HMAC-SHA256 over this message with auth_tag zeroed, its first 16 bytes, under
                            #   the key of the link it travels (docs/ros.md, Authentication); zeros: no key
