# One score per heading bin around the vehicle (A_k from affordance_head, V_k from frontier_selector).

std_msgs/Header header   # frame_id is base_link; headings are counter-clockwise from x (REP 103)
float32 angle_min        # heading of the centre of the first bin [rad]
float32 angle_increment  # heading step between bin centres [rad]
float32[] scores         # one per bin; NaN for bins outside the camera's field of view
