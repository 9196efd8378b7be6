# The out-of-distribution terrain style of the evaluation (issue 7): denser forest, higher hills, more rock,
# a dry landscape and narrower trails than the default worlds the decoder is trained on.
# Keys are farsight_world::WorldParams; `farsight record --world-params` reads this file (the seed comes
# from --world-seed).
forest_density: 0.6
water: 0.1
hills_amplitude_m: 16.0
rock_outcrops: 0.8
trail_width_m: 2.2
