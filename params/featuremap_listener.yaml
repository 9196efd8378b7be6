# featuremap_listener: logs each FeatureMap it receives.
/**/listener:
  ros__parameters:
    use_sim_time: false
    hang_after: 0   # fault injection for tests: the core hangs after this many FeatureMaps (0 never)
