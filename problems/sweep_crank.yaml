# How the paper robot's proper range depends on the crank length (SPEC.md: the range depends
# mainly on l_TB). `python -m rss6opt solve problems/sweep_crank.yaml` runs every point on a Dask
# LocalCluster (2 workers) and writes results/sweep_crank/ (points.csv, points.md, range.png);
# finished points are kept in results/sweep_crank/points/, so an interrupted sweep resumes.
kind: sweep
base: sweep/max_range_fast.yaml       # the robot defaults to the base problem's robot
parameters:
  crank_length: {low: 45, high: 80, num: 8}   # mm
design: grid
cluster: {executor: dask, n_workers: 2, threads_per_worker: 1, retries: 2}
