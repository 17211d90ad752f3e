# Topic /augur/likelihood_arrays: one sample per augurd worker per input message, with every estimate that worker produced for it.
std_msgs/Header header   # stamp = the latest stamp of the estimates; frame_id = theirs when they share one, else ""
BehaviorEstimate[] estimates  # never empty; each exactly as /augur/likelihoods carries it
