%YAML:1.0
# The fixed-lag smoother's window against its error, beside the EKF and the batch smoother:
# both scenes, 5 seeds, 60 s rendered runs with the robot following, camera and sonar fused.
#   camsonar study --spec=data/studies/lag.yaml --out=out/lag --jobs=2   (lag_vs_error.png)
name: lag
scenes: [indoor, outdoor]
seed_count: 5
robot: follow
duration_s: 60
rendered: 1
sensor_sets: ["camera,sonar"]
estimators: "ekf,fixed_lag,batch"
vary:
  lag_s: [0.25, 0.5, 1, 2, 4]
