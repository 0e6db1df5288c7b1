# A pop-up threat as a UAV's sensor detects it or a UAV reports it (seed 000 §4): a hazard
# field like a known hostile area. Cells are the paper's 1-based grid coordinates.
float64 centre_x            # cells, 1-based
float64 centre_y
float64 intensity           # hazard rate at the centre, 1/cell
float64 radius              # cells: the hazard falls as exp(-(d / radius)^2)
