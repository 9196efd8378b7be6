# featuremap_listener: logs each FeatureMap it receives; it has no parameters of its own.
/**/listener:
  ros__parameters:
    use_sim_time: false
