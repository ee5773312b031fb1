python benchmarks/sensing_study.py --ablation --arms twolink,ur5 --presets encoder16 --write --json benchmarks/results/sensing/ablation.json
