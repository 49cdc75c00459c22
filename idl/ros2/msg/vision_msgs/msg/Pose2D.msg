# Represents a 2D pose (coordinates and a radian rotation). Rotation is positive counterclockwise.

vision_msgs/Point2D position
float64 theta
