# A 30 m x 15 m office floor as ROS map_server reads it (drawn by
# scripts/draw_office_map.py). Origin: the map's lower-left corner in the world.
image: office.pgm
resolution: 0.05
origin: [-15.0, -7.5, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
