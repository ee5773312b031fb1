python benchmarks/sensing_study.py --arms panda --presets ur --controllers pd,robust_fel,robust_fel_desired --seed 3 --json benchmarks/results/sensing/panda_ur_seed3.json
