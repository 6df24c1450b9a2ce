# The worked example of doc/studies.md: the QP's alpha x delta front on the dynamic plant,
# its joint states at 100 Hz and at 500 Hz, two seeds each (60 runs of 20 s).
#   baxter_ctrl study doc/studies/alpha_delta_dynamic.yaml --out out/alpha-delta --plot
config: controller.yaml
duration: 20.0
plants: [dynamic]
plant: {publish_rate: [100, 500], latency: [0.002], jitter: [0.0]}
grid:
  controller: [qp]
  alpha: [0.0, 0.25, 0.5, 0.75, 1.0]
  delta: [0.0005, 0.001, 0.002]
seeds: [0, 1]
error_bound_mm: 1.5               # settled max |e|: the arm lags delta on this plant
