# Local traversability cost around the vehicle, from salon_costmap.

std_msgs/Header header   # frame_id is odom
nav_msgs/MapMetaData info  # resolution, size and origin of the grid (as in nav_msgs/OccupancyGrid)
float32[] cost           # row-major from the origin cell, width*height values in [0,1]; 1 is lethal, NaN unknown
