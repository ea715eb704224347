# Base problem of problems/sweep_crank_rod.yaml: the level-platform constant-orientation workspace
# on a 3 mm grid, in a region large enough for cranks up to 80 mm and rods of 220-280 mm (a solve
# fails, rather than under-reports, if the workspace touches the region's faces).
kind: workspace
robot: ../robots/paper.yaml
region: {center: home, x: [-130, 130], y: [-130, 130], z: [-90, 70]}
orientations:
  - {label: level, rpy: [0, 0, 0]}
sampling:
  grid: {step: 3.0}
