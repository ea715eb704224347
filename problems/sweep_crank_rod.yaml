# Proper range and workspace volume over crank length x rod length (paper robot's joints).
# `python -m rss6opt solve problems/sweep_crank_rod.yaml` writes results/sweep_crank_rod/
# (points.csv, range_heatmap.png, pareto.png: range against workspace volume).
kind: sweep
base: [sweep/max_range_fast.yaml, sweep/workspace_fast.yaml]
parameters:
  crank_length: {values: [45, 55, 65, 80]}   # mm
  rod_length: {values: [220, 250, 280]}      # mm
design: grid
cluster: {executor: dask, n_workers: 2, threads_per_worker: 1, retries: 2}
