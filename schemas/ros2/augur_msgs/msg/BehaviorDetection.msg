# Topic /augur/detections: one sample each time a detected behavior instance changes.
# An instance goes started -> confirmed -> ended, or started -> abandoned (docs/recognition.md).
std_msgs/Header header   # stamp = time of the event that caused this update
uint64 agent_id
string encoder           # encoder channel of the model
string behavior          # the model's name
uint64 hypothesis        # id of the hypothesis (start point) behind the instance; unique per agent
string state             # "started" | "confirmed" | "ended" | "abandoned"
builtin_interfaces/Time start  # when the instance began (sensor time)
builtin_interfaces/Time end    # its latest event so far; final once ended or abandoned
uint32 t                 # events in the instance so far
float64 likelihood       # the paper's L of the model over the instance, at this update
float64 posterior        # exclusive posterior of the model over the instance, at this update
float64 confidence       # in [0, 1]: how sure augurd is that the instance is real
