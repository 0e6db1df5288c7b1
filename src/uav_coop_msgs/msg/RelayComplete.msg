# World -> one UAV at step k (topic /uavN/relay_complete): every radio message of step k has
# been relayed or dropped. delivered_from lists whose messages were delivered to this UAV,
# so it can tell when it holds all of them (topics are not ordered against each other).
std_msgs/Header header      # stamp: simulated time of step k
uint32 step                 # k
uint16[] delivered_from     # sender ids whose step-k TeamMessage was delivered to this UAV
