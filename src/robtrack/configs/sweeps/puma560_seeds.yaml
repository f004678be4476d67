# The PUMA 560 (configs/puma560.yaml) over 20 switching seeds: payloads 0 / 1 / 2.5 kg switching
# at random (mean dwell 2 s), Theorem 1 with the high-gain observer.
name: puma560_seeds
base: ../puma560.yaml
seeds: 20
