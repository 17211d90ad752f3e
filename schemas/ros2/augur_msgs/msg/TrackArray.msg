# Topic /augur/tracks: one sample per sensor frame.
std_msgs/Header header  # stamp = time of the sensor frame
Track[] tracks
