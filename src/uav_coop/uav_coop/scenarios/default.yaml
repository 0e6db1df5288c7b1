# The seed-001 Figure 1/5 setup (paper coordinates: cells run from (1, 1) to (50, 50)).
name: default
description: >
  Four vehicles at the corners of a 50x50 grid search for three stationary targets with
  uncertain prior information: Gaussian peaks of width 4 at (40,40), (6,46) and (50,6)
  with heights 3/2/1 = the targets' priorities, each true target one width (4 cells) from
  its peak centre. The paper's figure does not give the directions; ours are stated here.
grid: {width: 50, height: 50}
k_max: 625          # the exhaustive-search horizon: one 25x25 quadrant per vehicle
seed: 0
planner: mppp     # es | ppp | mppp (or any registered planner)
vehicles:           # start cell and initial heading (degrees, counter-clockwise from +x)
  - {start: [1, 1], heading: 45}
  - {start: [50, 1], heading: 135}
  - {start: [1, 50], heading: 315}
  - {start: [50, 50], heading: 225}
prior:
  peaks:
    - {centre: [40, 40], height: 3, width: 4}
    - {centre: [6, 46], height: 2, width: 4}
    - {centre: [50, 6], height: 1, width: 4}
targets:            # one per peak, same order; priority = mission credits
  - {cell: [40, 36], priority: 3, peak: 0}
  - {cell: [10, 46], priority: 2, peak: 1}
  - {cell: [46, 6], priority: 1, peak: 2}
