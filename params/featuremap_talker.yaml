# featuremap_talker: the demo's stand-in for radio_features.
/**/talker:
  ros__parameters:
    rate_hz: 10.0        # publish rate [Hz], (0, 100]
    channels: 384        # C, like DINOv2-S/14
    height: 16           # h feature cells
    width: 16            # w feature cells
    half: false          # send IEEE half values (half the bandwidth)
    model_id: demo_pattern
