# Topic /augur/models (transient local): the whole catalogue.
std_msgs/Header header
uint64 revision          # increments on every change
ModelInfo[] models
