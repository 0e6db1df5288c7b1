# Delivery counts of one directed link, published by the world's relay (topic /link_stats,
# one message per link and update). Only emulated drops are counted here: DDS is reliable.
std_msgs/Header header      # stamp: simulated time of the update
uint16 sender
uint16 receiver
uint32 step                 # the step up to which the counts run
uint32 sent                 # messages offered to this link
uint32 delivered
uint32 dropped_range        # dropped: receiver out of communication range
uint32 dropped_loss         # dropped: the loss model
uint32 dropped_receiver_lost  # dropped: receiver marked lost
