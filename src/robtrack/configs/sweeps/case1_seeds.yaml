# Case 1 over 100 switching seeds: the spread the paper's single random switching signal hides.
name: case1_seeds
base: ../case1.yaml
seeds: 100
