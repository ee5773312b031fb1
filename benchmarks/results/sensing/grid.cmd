python benchmarks/sensing_study.py --write --json benchmarks/results/sensing/grid.json
