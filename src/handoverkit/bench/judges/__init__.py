"""The judges: what happened in an episode, decided from the simulator's truth (only bench reads it).

- human_to_robot.py: `HumanToRobotJudge`, success or a drop of a human-to-robot episode;
- robot_to_human.py: `RobotToHumanJudge`, success, wrong orientation or a drop of a robot-to-human one;
- sensing.py: `SensingJudge`, how often the robot's beliefs (held, released) agree with the truth.

The episode runner (bench/episode.py) and the Gymnasium environments (envs/) call them each period.
"""
