"""Measurements behind the figures the README and docs quote, one module per measurement.

Each module runs one measurement and returns its result, whose `summary_lines()` are what the
matching script in `scripts/` prints (the scripts only parse the command line):

- `sim_speed`: physics real-time factor and milliseconds per RGB-D frame (`scripts/bench_sim.py`);
- `planning_speed`: RRT-Connect to random handover targets (`scripts/bench_planning.py`);
- `perception_speed`: time per frame of the perception chain (`scripts/bench_perception.py`);
- `perception_accuracy`: the perception chain against ground truth (`scripts/perception_accuracy.py`);
- `mediapipe_rate`: how often MediaPipe finds the simulated giver hand (`scripts/mediapipe_detection_rate.py`);
- `batch_speed`: episodes per hour serially, in local processes and on Ray (`scripts/bench_batch.py`);
- `call_times`: wall time of repeated calls (`scripts/measure_affordance_speed.py`, `scripts/measure_segmenter_speed.py`).

The stiffness measurement (`scripts/measure_stiffness.py`) is `handoverkit.bench.stiffness`.
The modules are not imported here: some load MediaPipe or OMPL.
"""
