# Topic /augur/truth (augur-sim only): what one agent did over one stretch of time, under one
# track id, published once the stretch has ended. A new track id splits a segment.
std_msgs/Header header   # stamp = when the segment ended
uint32 agent             # the simulator's agent number, 1..K
uint64 track_id          # id of the track that followed the agent; 0 while none did
string behavior          # behavior name, or "none" (pauses and aimless motion)
builtin_interfaces/Time start
builtin_interfaces/Time end
