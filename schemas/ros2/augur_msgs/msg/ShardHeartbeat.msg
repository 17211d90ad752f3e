# Topic augur_internal/shard_heartbeat/K/N (augurd to augurd, hidden from ROS 2): a primary's heartbeat.
builtin_interfaces/Time stamp
uint32 shard_index
uint32 shard_count
uint64 instance_id       # random, new at every start of the writing augurd (never 0)
string role              # "primary"
uint64 sequence_number   # +1 each heartbeat of this instance, from 1
