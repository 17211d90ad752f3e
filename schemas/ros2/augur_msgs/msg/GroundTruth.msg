# Topic /augur/ground_truth (augur-sim only): the truth, for evaluation.
std_msgs/Header header
uint64 agent_id
float64 x
float64 y
float64 theta
float64 vx
float64 vy
string behavior          # behavior being executed, "" when idle
uint32 episode
float64 fraction         # fraction of the behavior executed, by distance
