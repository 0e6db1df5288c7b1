# Delivery counts of one directed link, published by the world's relay (topic /link_stats,
# one message per link and update). Only emulated drops are counted here: DDS is reliable.
std_msgs/Header header      # stamp: simulated time of the update
uint16 sender
uint16 receiver
uint32 step                 # the step up to which the counts run
uint32 sent                 # messages offered to this link
uint32 delivered
uint32 dropped_range        # dropped: receiver out of communication range
uint32 dropped_loss         # dropped: a loss model (Bernoulli, Gilbert-Elliott, path loss)
uint32 dropped_bandwidth    # dropped: over the link's bytes-per-step budget
uint32 dropped_receiver_lost  # dropped: receiver marked lost
uint32 in_flight            # accepted, delayed, not yet delivered
