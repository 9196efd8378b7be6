# The simulated Viking alone: every sensor topic of the real vehicle, driven by /viking/cmd.
#   farsight launch launch_specs/viking_sim.launch.yaml course:=courses/course_1.yaml time_mode:=lockstep
launch:
- arg:
    name: time_mode
    default: realtime
    description: realtime, fast or lockstep
- arg:
    name: world_seed
    default: "7"
    description: seed of the procedural world
- arg:
    name: course
    default: ""
    description: a course file (courses/course_1.yaml ...); empty for the procedural world_seed
- arg:
    name: camera
    default: 512x272
    description: camera resolution, 1024x544, 512x272 or 256x136
- node:
    pkg: viking_sim
    exec: viking_sim
    name: viking_sim
    respawn: "false"
    param:
    - from: params/viking_sim.yaml
    - name: time_mode
      value: $(var time_mode)
    - name: world_seed
      value: $(var world_seed)
    - name: camera
      value: $(var camera)
    - name: course
      value: $(var course)
