"""Reports: the files of each problem kind (result.json, tables, plots) and its job."""
