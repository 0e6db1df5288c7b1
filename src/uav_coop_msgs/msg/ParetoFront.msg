# The Pareto set of the transit's reference plans (seed 000 eq. 1): the non-dominated
# solutions of a sweep of the coefficients λ on what is known before take-off (topic
# /ground/pareto_front, latched: a late joiner gets it). The plan the UAVs fly is the one
# for the scenario's λ, on /ground/reference_plan.
std_msgs/Header header      # stamp: simulated time 0 (planned before take-off)
uint32 sweep_size           # λ vectors solved (the scenario's one among them)
ReferencePlan[] solutions   # the non-dominated ones, each with its λ_j, J_j, survival and paths
