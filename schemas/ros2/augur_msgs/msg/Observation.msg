# One pre-encoded symbol from an external encoder.
uint64 agent_id
string encoder          # encoder channel; models with this encoder score it
uint32 symbol           # 0-based, < M of the encoder
uint64 sequence_number  # per agent, +1 each observation; a gap is counted and reported
builtin_interfaces/Time stamp
