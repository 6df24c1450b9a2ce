# The engine's benchmark (README, doc/studies.md): 40 runs of 10 s on the dynamic plant.
#   baxter_ctrl study doc/studies/bench_dynamic.yaml --out out/bench-1 --workers 1
#   baxter_ctrl study doc/studies/bench_dynamic.yaml --out out/bench-2 --workers 2
config: controller.yaml
duration: 10.0
plants: [dynamic]
grid:
  controller: [qp]
  alpha: [0.0, 0.25, 0.5, 0.75, 1.0]
seeds: [0, 1, 2, 3, 4, 5, 6, 7]
