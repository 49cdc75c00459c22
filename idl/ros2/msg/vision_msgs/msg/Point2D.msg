# Represents a 2D point in pixel coordinates.
# XY matches the sensor_msgs/Image convention: X is positive right and Y is positive down.

float64 x
float64 y
