# Topic /augur/observations.
std_msgs/Header header
Observation[] observations
