# Seed 000's Figure 4 setting: a start area (west), a destination area (east), known hostile
# areas between them, possible pop-up areas, and a pop-up threat that appears in flight and
# is detected only when a UAV comes within 8 cells of it. Cells are 1-based [x, y].
name: transit
description: >
  Four UAVs cross from the west edge to destination points on the east edge, in reverse
  order, so that their paths must cross. Three known hostile areas; two possible pop-up
  areas; the real pop-up threat appears at step 25 in the middle of the lower corridor.
grid: {width: 50, height: 50}
k_max: 625
seed: 0
planner: mppp
vehicles:
  - {start: [1, 8], heading: 0}
  - {start: [1, 20], heading: 0}
  - {start: [1, 32], heading: 0}
  - {start: [1, 44], heading: 0}
prior:
  peaks:
    - {centre: [40, 40], height: 3, width: 4}
    - {centre: [6, 46], height: 2, width: 4}
    - {centre: [50, 6], height: 1, width: 4}
targets:
  - {cell: [40, 36], priority: 3, peak: 0}
  - {cell: [10, 46], priority: 2, peak: 1}
  - {cell: [46, 6], priority: 1, peak: 2}
transit:
  goals: [[49, 42], [49, 30], [49, 18], [49, 6]]
  hostile:
    - {centre: [25, 26], intensity: 0.25, radius: 6}
    - {centre: [14, 40], intensity: 0.15, radius: 4}
    - {centre: [36, 12], intensity: 0.15, radius: 4}
  popup_areas:
    - {centre: [28, 14], probability: 0.3, intensity: 0.3, radius: 4}
    - {centre: [30, 40], probability: 0.2, intensity: 0.3, radius: 4}
  popup: {centre: [27, 15], intensity: 0.4, radius: 4, step: 25, detect_range: 8}
  dubins: {speed: 0.5, min_turn_radius: 1.5}   # cells per step; cells
  lambdas: [0.25, 0.25, 0.25, 0.25]
  max_steps: 400
