# Topic /augur/status: daemon health, published periodically.
std_msgs/Header header
float64 uptime_s
uint32 models_loaded
uint32 model_errors
uint32 agents
uint32 max_agents        # the configured limit on tracked agents
uint64 agents_evicted    # agents dropped to stay within max_agents
uint64 agents_expired    # agents dropped after idle_timeout without input
uint64 tracks_received
uint64 observations_received
uint64 estimates_published
float64 track_rate_hz
float64 estimate_rate_hz
Counter[] rejected       # rejected input, by reason
Counter[] sessions_ended # agents' model sessions the daemon ended, by reason ("model_removed")
