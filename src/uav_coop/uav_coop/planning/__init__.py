"""Path planning under risk (seed 000 §4): Dubins curves first; the Pareto planner and the
foraging refinement build on them."""
