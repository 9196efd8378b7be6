# The small graph demo: a FeatureMap talker and a listener on /radio/features, both respawned if they die.
#   farsight launch launch_specs/feature_demo.launch.yaml rate_hz:=20.0
launch:
- arg:
    name: rate_hz
    default: "10.0"
    description: FeatureMap publish rate [Hz]
- arg:
    name: listener_hang_after
    default: "0"
    description: fault injection for tests — the listener's core hangs after this many FeatureMaps (0 never)
- node:
    pkg: farsight_demo
    exec: featuremap_talker
    name: talker
    namespace: demo
    respawn: "true"
    respawn_delay: 1.0
    param:
    - from: params/featuremap_talker.yaml
    - name: rate_hz
      value: $(var rate_hz)
    remap:
    - from: features
      to: /radio/features
- node:
    pkg: farsight_demo
    exec: featuremap_listener
    name: listener
    namespace: demo
    respawn: "true"
    respawn_delay: 1.0
    param:
    - from: params/featuremap_listener.yaml
    - name: hang_after
      value: $(var listener_hang_after)
    remap:
    - from: features
      to: /radio/features
