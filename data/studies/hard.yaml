%YAML:1.0
# Table 1 on the hard scenes (docs/scenes.md): 2 scenes x 10 seeds x 3 sensor sets, 60 s rendered runs with
# the robot following the person, every estimator. docs/study.md describes every field.
#   camsonar study --spec=data/studies/hard.yaml --out=out/hard --jobs=2
name: hard
scenes: [indoor-hard, outdoor-hard]
seed_count: 10
first_seed: 1
robot: follow
duration_s: 60
rendered: 1
sensor_sets: ["camera,sonar", camera, sonar]
estimators: "ekf,rts,fixed_lag,batch"
